"""A study's language and wording: what a participant reads (``texts``), the experimenter's page
for it (``views``, ``forms``, ``urls``) and the translation catalogues' build step (``catalogues``)."""
# Migration 0006 names the validator study.wording.validate_overrides; migrations do not change.
from study.wording.texts import validate_overrides  # noqa: F401
