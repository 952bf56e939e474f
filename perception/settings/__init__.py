"""One settings schema: the declarative core (:mod:`perception.settings.core`) and the
perception groups declared once (:mod:`perception.settings.groups`); ``render`` writes
the tables (text, Markdown, JSON)."""

from perception.settings.core import Group, Setting, check_dotted, defaults, lookup, validate
from perception.settings.groups import DETECTOR, ENCODER, GROUPS, PERCEPTION, TRACKER

__all__ = ["DETECTOR", "ENCODER", "GROUPS", "Group", "PERCEPTION", "Setting", "TRACKER",
           "check_dotted", "defaults", "lookup", "validate"]
