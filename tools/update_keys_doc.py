"""Rewrite the generated table at the end of docs/scenario-keys.md (``apf-mj keys --builtin``),
keeping the hand-written sections above it.

    python tools/update_keys_doc.py
"""

from __future__ import annotations

from pathlib import Path

from apf_mj.cli import keys_markdown

DOC = Path(__file__).resolve().parents[1] / "docs" / "scenario-keys.md"
HEADER = "| key | default | meaning |"


def main() -> None:
    text = DOC.read_text(encoding="utf-8")
    head = text[: text.index(HEADER)] if HEADER in text else text.rstrip("\n") + "\n\n"
    DOC.write_text(head + keys_markdown(builtin=True), encoding="utf-8")


if __name__ == "__main__":
    main()
