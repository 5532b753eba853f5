"""Identifiers shared by the kernels and the host: normal contact models and wall ids.

Python enums, so that the host (config names, tables, tools) and the kernels (``wp.constant``)
take their values from one declaration.
"""

from enum import IntEnum


class NormalModel(IntEnum):
    """Normal contact law of an interaction (docs/model.md)."""

    HYSTERETIC = 0  # Walton-Braun loading/unloading spring (paper Eq. 9)
    SPRING_DASHPOT = 1  # linear spring-dashpot

    @property
    def config_name(self) -> str:
        """The name used in config files (``interactions.*.model``)."""
        return self.name.lower()


class Wall(IntEnum):
    """The six container walls, in the order of the wall contact slots."""

    FLOOR = 0
    LID = 1
    X_LOW = 2  # x = 0
    X_HIGH = 3  # x = Lx
    Y_LOW = 4  # y = 0
    Y_HIGH = 5  # y = Ly


#: Config names of the normal models -> kernel value.
NORMAL_MODELS = {m.config_name: int(m) for m in NormalModel}
#: Wall names in slot order.
WALL_NAMES = tuple(w.name.lower() for w in Wall)
