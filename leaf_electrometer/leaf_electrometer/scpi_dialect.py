"""SCPI header rules shared by the virtual instruments: short forms, optional nodes, errors."""

from __future__ import annotations

import re

VOWELS = "AEIOU"


class ScpiError(Exception):
    def __init__(self, code: int, text: str) -> None:
        super().__init__(text)
        self.code, self.text = code, text


def short_form(mnemonic: str) -> str:
    """SCPI short form: 4 letters, or 3 when the 4th is a vowel (plus a numeric suffix)."""
    m = re.fullmatch(r"([A-Z*]+?)(\d*)", mnemonic.upper())
    word, suffix = (m.group(1), m.group(2)) if m else (mnemonic.upper(), "")
    if len(word) > 4:
        word = word[:3] if word[3] in VOWELS else word[:4]
    return word + suffix


def normalise(header: str) -> str:
    nodes = [short_form(n) for n in header.strip(":").split(":") if n]
    if nodes and nodes[0] == "SENS":
        nodes = nodes[1:]
    if len(nodes) > 1 and nodes[1] == "DC":
        nodes.pop(1)
    if nodes and nodes[-1] == "UPP":
        nodes.pop()
    if nodes[-2:] == ["ADIS", "STAT"]:
        nodes.pop()
    return ":".join(nodes)


def parse_bool(arg: str) -> bool:
    a = arg.strip().upper()
    if a in ("ON", "1"):
        return True
    if a in ("OFF", "0"):
        return False
    raise ScpiError(-224, "Illegal parameter value")


def parse_number(arg: str, lo: float, hi: float) -> float:
    try:
        v = float(arg)
    except ValueError:
        raise ScpiError(-224, "Illegal parameter value") from None
    if not lo <= v <= hi:
        raise ScpiError(-222, "Parameter data out of range")
    return v
