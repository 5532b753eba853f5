"""Regenerate the key table of docs/config.md from the schema: ``python tools/make_config_docs.py``.

The table sits between the two marker lines; tests/test_config_docs.py fails when it is stale.
"""

from pathlib import Path

from warpdem.config import schema_markdown

BEGIN = "<!-- begin generated key table: python tools/make_config_docs.py -->"
END = "<!-- end generated key table -->"
DOC = Path(__file__).resolve().parents[1] / "docs" / "config.md"


def main():
    text = DOC.read_text()
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    DOC.write_text(f"{head}{BEGIN}\n{schema_markdown()}{END}{tail}")
    print(f"rewrote the key table of {DOC}")


if __name__ == "__main__":
    main()
