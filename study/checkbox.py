"""A checkbox field that takes only what a checkbox sends."""
from __future__ import annotations

from django import forms
from django.core.exceptions import ValidationError

# What a checkbox (or a client speaking for one) may send; Django's BooleanField takes any other
# text as ticked, so a stray value would silently exclude a participant or open a link.
TICKED = ("on", "true", "1", "yes")
UNTICKED = ("", "off", "false", "0", "no")


class StrictCheckbox(forms.CheckboxInput):
    """A checkbox whose posted text reaches the field as sent (Django's turns any text into True)."""

    def value_from_datadict(self, data, files, name):
        return data.get(name)


class StrictBooleanField(forms.BooleanField):
    """A checkbox that refuses a value no checkbox sends (``error_messages["invalid"]``, by
    default naming the value)."""

    widget = StrictCheckbox
    default_error_messages = {"invalid": "%(value)s is not a checkbox's value: expected on or off"}

    def to_python(self, value):
        if isinstance(value, bool) or value is None:
            return bool(value)
        text = str(value).strip().lower()
        if text in TICKED:
            return True
        if text in UNTICKED:
            return False
        raise ValidationError(self.error_messages["invalid"], code="invalid", params={"value": repr(str(value)[:40])})
