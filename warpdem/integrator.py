"""The Integrator: one velocity-Verlet step as kernel launches, and the CUDA graph cache.

One step (docs/model.md): half kick with the forces of t and drift (``kick_drift``), the device
clock to t + dt, the neighbour-list check with its conditional rebuild, every force at t + dt
with the mid-step velocities (``kernels.forces.compute``), the second half kick with the
blow-up checks (``kick``). On CUDA the step of each mode (vibrating, settling with a given drag)
is captured once in a graph and replayed (``steps_per_graph`` steps to a graph, and one-step
graphs for what is left of a chunk); elsewhere, or if a one-step capture fails, it is launched
kernel by kernel (a failed capture of several steps falls back to one-step graphs). The
Integrator holds no physics state of its own: it launches on the model, state, contacts and
neighbour list it was given.

A neighbour-list rebuild that does not fit its tables halts the step on the device (every later
kernel returns at once, ``kernels.neighbors.halted``). After each chunk the Integrator looks at the
halt flags; if set, it grows the spill pool (``NeighborList.grow``), finishes the halted step from its
rebuild on, drops the captured graphs (they hold the old tables) and carries on. The result is
the same, bit for bit on the CPU, as a run whose tables were large enough from the start.
"""

from __future__ import annotations

import logging

import warp as wp

from .checks import whole_number
from .kernels import forces as kf
from .kernels import integrate as ki

log = logging.getLogger("warpdem")


class Integrator:
    """Launchers of the step over the parts of a simulation (all keyword arguments, SI units).

    model, state: kernels.state.ParticleModel / ParticleState; contacts: warpdem.contacts.Contacts;
    neighbors: warpdem.neighbors.NeighborList; walls, box: kernel records; pair_params,
    wall_params: kernels.contact_laws.InteractionParams; gravity: wp.vec3d [m/s^2]; clock: the
    device step counter; errors: kernels.errors.ErrorFlags; dt [s]; speed_limit [m/s];
    penetration_limit [radii]; use_graph: capture steps in CUDA graphs (CUDA devices only);
    steps_per_graph: steps captured in one graph (fewer launches; a chunk's remainder replays a
    one-step graph; it drops to 1 if such a capture fails).
    """

    def __init__(self, *, model, state, contacts, neighbors, walls, box, pair_params, wall_params, gravity, clock,
                 errors, dt, speed_limit, penetration_limit, device, use_graph=True, steps_per_graph=1):
        self.model, self.state, self.contacts, self.neighbors = model, state, contacts, neighbors
        self.walls, self.box, self.pair_params, self.wall_params = walls, box, pair_params, wall_params
        self.gravity, self.clock, self.errors = gravity, clock, errors
        self.dt, self.speed_limit, self.penetration_limit = dt, speed_limit, penetration_limit
        self.device = device
        self.n = state.position.shape[0]
        self.uses_graph = bool(use_graph) and device.is_cuda
        self._graphs = {}
        self.steps_per_graph = steps_per_graph

    @property
    def steps_per_graph(self) -> int:
        """Steps captured in one CUDA graph (setting it drops the captured graphs)."""
        return self._steps_per_graph

    @steps_per_graph.setter
    def steps_per_graph(self, value):
        if not whole_number(value):
            raise ValueError(f"steps_per_graph must be a whole number >= 1, got {value!r}")
        self._steps_per_graph = int(value)
        self.drop_graphs()

    def drop_graphs(self):
        """Forget the captured steps (after a part they launch on was reallocated); the next advance recaptures."""
        self._graphs.clear()

    def _forces(self, *, drive, history_dt, damping_rate, stats):
        kf.compute(
            model=self.model, state=self.state, walls=self.walls, box=self.box, pair_table=self.contacts.pairs,
            wall_table=self.contacts.walls, pair_params=self.pair_params, wall_params=self.wall_params,
            drive=drive, gravity=self.gravity, damping_rate=damping_rate, dt=self.dt, history_dt=history_dt,
            clock=self.clock, penetration_limit=self.penetration_limit, errors=self.errors, stats=stats,
            halt=self.neighbors.halt, device=self.device,
        )

    def _kick(self):
        wp.launch(ki.kick, self.n, device=self.device,
                  inputs=[self.model, self.state, self.dt, self.speed_limit, self.clock, self.errors,
                          self.neighbors.halt])

    def initial_forces(self, *, drive, stats):
        """The forces of t = clock dt before the first step (velocity Verlet needs them); no history increment.

        Grows the tables first if the initial packing does not fit them.
        """
        self.neighbors.update(self.state.position)
        self._grow_while_halted()
        self._forces(drive=drive, history_dt=0.0, damping_rate=0.0, stats=stats)

    def launch_step(self, *, drive, damping_rate, stats):
        """The launches of one step (also what a graph captures)."""
        halt = self.neighbors.halt
        wp.launch(ki.kick_drift, self.n, inputs=[self.model, self.state, self.dt, drive, self.clock, stats, halt],
                  device=self.device)
        wp.launch(ki.advance_clock, 1, inputs=[self.clock, halt], device=self.device)
        self.neighbors.update(self.state.position)
        self._forces(drive=drive, history_dt=self.dt, damping_rate=damping_rate, stats=stats)
        self._kick()

    def advance(self, steps: int, *, drive, damping_rate, stats, mode, chunk: int, after_chunk):
        """Run ``steps`` steps in chunks of at most ``chunk``; ``after_chunk(k)`` follows each chunk of k steps.

        ``mode`` keys the graph cache (one captured step per drive, drag and statistics mode). A chunk
        in which a rebuild overflowed ends at the halted step, which is finished after the tables grow.
        """
        done = 0
        while done < steps:
            k = min(chunk, steps - done)
            start = int(self.clock.numpy()[0])
            if self.uses_graph:
                self._replay(k, mode, drive, damping_rate, stats)
            else:
                for _ in range(k):
                    self.launch_step(drive=drive, damping_rate=damping_rate, stats=stats)
            if self.neighbors.overflow() is not None:
                # the halted step advanced the clock, then stopped at its rebuild (every later
                # launch of the chunk returned at once): finish it
                k = int(self.clock.numpy()[0]) - start
                self._grow_while_halted()
                self._forces(drive=drive, history_dt=self.dt, damping_rate=damping_rate, stats=stats)
                self._kick()
            done += k
            after_chunk(k)

    def _replay(self, k, mode, drive, damping_rate, stats):
        """Run ``k`` steps as graph launches: ``steps_per_graph`` at a time, then one at a time.

        If a capture of several steps fails, one-step graphs take over (``steps_per_graph`` becomes
        1); if a one-step capture fails, plain launches.
        """
        for size, launches in graph_launches(k, self.steps_per_graph):
            graph, ran = (None, 0)
            if self.uses_graph:
                graph, ran = self._graph_for((mode, size), size, drive, damping_rate, stats)
            if graph is None and size > 1 and self.uses_graph:
                # one-step graphs from now on, for every mode: drop the multi-step graphs of the others
                self._steps_per_graph = 1
                self._graphs = {key: g for key, g in self._graphs.items() if key[1] == 1}
                self._replay(size * launches, mode, drive, damping_rate, stats)
                continue
            if graph is None:
                for _ in range(size * launches):
                    self.launch_step(drive=drive, damping_rate=damping_rate, stats=stats)
                continue
            for _ in range(launches - ran // size):
                wp.capture_launch(graph)

    def _grow_while_halted(self):
        """Grow the pair rows that overflowed and rebuild the list until it fits."""
        while (need := self.neighbors.overflow()) is not None:
            before = len(self.neighbors.growths)
            self.neighbors.grow(need)
            self.drop_graphs()  # captured with the old tables
            for table, old, new, _ in self.neighbors.growths[before:]:
                log.info("step %d: %s grown from %d to %d (a rebuild needed %d)", int(self.clock.numpy()[0]),
                         table, old, new, need)
            self.neighbors.rebuild(self.state.position)

    def _graph_for(self, key, size, drive, damping_rate, stats):
        """(captured graph of ``size`` steps for this key, or None if capture fails here; steps it already
        ran: 0 or ``size``). A failed one-step capture switches graphs off."""
        graph = self._graphs.get(key)
        if graph is not None:
            return graph, 0
        try:
            graph = self._capture(size, drive, damping_rate, stats)
            wp.capture_launch(graph)  # instantiate (and run) once: this is where it can fail
        except Exception as exc:  # noqa: BLE001 - any capture failure falls back
            # the failed launch ran nothing; the capture itself launched nothing either
            if size > 1:
                log.warning("CUDA graph capture of %d steps failed (%s); falling back to one-step graphs", size, exc)
            else:
                log.warning("CUDA graph capture failed (%s); falling back to kernel-by-kernel launches", exc)
                self.uses_graph = False
            return None, 0
        self._graphs[key] = graph
        return graph, size  # instantiating it ran its steps

    def _capture(self, size, drive, damping_rate, stats):
        """The launches of ``size`` steps captured in a CUDA graph (not yet run)."""
        # modules are loaded before capturing (Warp's default), none compiles inside the capture
        with wp.ScopedCapture(device=self.device) as capture:
            for _ in range(size):
                self.launch_step(drive=drive, damping_rate=damping_rate, stats=stats)
        return capture.graph


def graph_launches(steps: int, steps_per_graph: int) -> list[tuple[int, int]]:
    """How ``steps`` steps split into graph launches: [(steps in the graph, launches), ...], the
    ``steps_per_graph`` graph first, then one-step graphs for the remainder (empty entries left out)."""
    whole, rest = divmod(int(steps), int(steps_per_graph))
    plan = [(int(steps_per_graph), whole), (1, rest)] if steps_per_graph > 1 else [(1, int(steps))]
    return [(size, n) for size, n in plan if n > 0]
