"""What counts as a word of a command: one rule for the memory, which
reads commands word by word, and for the scenario check, which refuses a
command the memory could not read before a run starts."""

from __future__ import annotations

import re
import unicodedata

_TOKEN = re.compile(r"[a-z0-9']+")


def tokenize(text: str) -> list[str]:
    """Lower-case words of Latin letters and digits; accents are dropped
    ("café" reads "cafe"), other scripts are not words here."""
    if not text.isascii():
        text = "".join(c for c in unicodedata.normalize("NFKD", text) if not unicodedata.combining(c))
    return _TOKEN.findall(text.lower())


def command_problem(command: str) -> tuple[str, str] | None:
    """Why `command` cannot be read, as (kind, message): "script" (words
    only in another script than Latin letters) or "empty" (no words at
    all); None when it has words."""
    if tokenize(command):
        return None
    if any(c.isalpha() for c in command):
        return "script", f"{command[:60]!r} has no words in Latin letters; the memory reads English commands"
    return "empty", f"{command[:60]!r} has no words"
