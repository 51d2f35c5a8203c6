"""The participant's forms: one per kind of step. Limits sit on the fields; every value is checked
here on the server whatever the page allowed. Labels and messages are in the active language
(the participant's, ``study.wording.texts.participant_language``), with the study's wording
(``wording=``, a ``study.wording.Wording``) where it overrides the protocol's."""
from __future__ import annotations

from django import forms
from django.core.exceptions import ValidationError
from django.utils.translation import gettext as _
from django.utils.translation import gettext_lazy

from study import protocol
from study.checkbox import StrictBooleanField
from study.wording.texts import Wording

MAX_TOUCH_MS = 24 * 3600 * 1000  # a first touch later than a day after the view was shown is not plausible


class StepForm(forms.Form):
    """Every participant form names the step it answers (and, on trial steps, the trial)."""

    step = forms.IntegerField(widget=forms.HiddenInput, min_value=0)
    trial = forms.IntegerField(widget=forms.HiddenInput, min_value=1, required=False)

    def __init__(self, *args, wording: Wording | None = None, **kwargs) -> None:
        self.wording = wording or Wording()
        super().__init__(*args, **kwargs)

    def field_errors(self) -> list[str]:
        """The fields' error messages for the page's error box: in the fields' order, each once."""
        messages: list[str] = []
        for name in self.fields:
            messages += [m for m in self.errors.get(name, ()) if m not in messages]
        return messages


class ContinueForm(StepForm):
    """Intro pages and the end of a Godspeed trial's animations: nothing but the step."""


class ConsentForm(StepForm):
    agree = StrictBooleanField(  # only a ticked box agrees (any other text is refused, not taken as a tick)
        error_messages={"required": gettext_lazy("Please tick the box to agree before continuing."),
                        "invalid": gettext_lazy("Please tick the box to agree before continuing.")},
    )

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.fields["agree"].label = self.wording["consent.agree"]


class DemographicsForm(StepForm):
    age = forms.IntegerField(min_value=protocol.AGE_RANGE[0], max_value=protocol.AGE_RANGE[1])
    sex = forms.ChoiceField(choices=protocol.SEX_CHOICES, widget=forms.RadioSelect)
    robot_experience = forms.TypedChoiceField(
        choices=[(i, str(i)) for i in range(protocol.EXPERIENCE_RANGE[0], protocol.EXPERIENCE_RANGE[1] + 1)],
        coerce=int, widget=forms.RadioSelect,
    )

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        for name in ("age", "sex", "robot_experience"):
            self.fields[name].label = self.wording[f"demographics.{name}"]
        self.fields["sex"].choices = [(code, self.wording[f"sex.{code}"]) for code, _ in protocol.SEX_CHOICES]


def _points(n: int) -> list[tuple[int, str]]:
    return [(i, str(i)) for i in range(1, n + 1)]


class GodspeedForm(StepForm):
    """All eleven semantic differentials, each required; field names ``scale__item``."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        for scale, items in protocol.GODSPEED_SCALES.items():
            for item, _left, _right in items:
                left, right = (self.wording[f"godspeed.{scale}.{item}.{end}"] for end in ("left", "right"))
                field = forms.TypedChoiceField(
                    label=f"{left} – {right}", choices=_points(protocol.GODSPEED_POINTS), coerce=int,
                    widget=forms.RadioSelect,
                    error_messages={"required": _("Please answer %(item)s.") % {"item": f"{left} – {right}"}},
                )
                field.left, field.right, field.scale = left, right, scale
                self.fields[f"{scale}__{item}"] = field

    def answers(self) -> list[tuple[str, str, int]]:
        """(scale, item, score) of every item, in the protocol's order."""
        return [(scale, item, self.cleaned_data[f"{scale}__{item}"])
                        for scale, items in protocol.GODSPEED_SCALES.items() for item, _left, _right in items]

    def grouped(self) -> list[tuple[str, list]]:
        """(scale title, bound fields) for the template."""
        return [(scale.capitalize(), [self[f"{scale}__{item}"] for item, _left, _right in items])
                for scale, items in protocol.GODSPEED_SCALES.items()]


class SliderField(forms.FloatField):
    """A slider value in [0, 1] on the grid of SLIDER_STEPS steps, stored as the grid point
    (k / SLIDER_STEPS): a value within 1e-6 of a step (a browser's float arithmetic) is snapped to
    it, anything further off is refused."""

    def __init__(self, **kwargs) -> None:
        super().__init__(min_value=0.0, max_value=1.0, widget=forms.HiddenInput, **kwargs)

    def validate(self, value) -> None:
        super().validate(value)  # required, finite
        # Out of range: the min/max validators refuse it, with their message. The grid is checked
        # only within range: 1e308 * SLIDER_STEPS overflows to inf, and round(inf) raises (issue 13).
        if value is None or not 0.0 <= value <= 1.0:
            return
        steps = value * protocol.SLIDER_STEPS
        if abs(steps - round(steps)) > 1e-6:
            raise ValidationError(_("A slider value must be one of its %(n)d steps."), code="slider_step",
                                  params={"n": protocol.SLIDER_STEPS})

    def clean(self, value):
        value = super().clean(value)
        return None if value is None else round(value * protocol.SLIDER_STEPS) / protocol.SLIDER_STEPS


class RatingForm(StepForm):
    """The three sliders, with the time and value of each slider's first touch."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        for name, _left, _right in protocol.SLIDERS:
            words = self.wording.slider_words(name)
            self.fields[name] = SliderField(error_messages={"required": _("Please set the %(slider)s slider.") % {"slider": words}})
            self.fields[f"{name}_first"] = SliderField(required=True)
            self.fields[f"{name}_touch_ms"] = forms.IntegerField(widget=forms.HiddenInput, min_value=0, max_value=MAX_TOUCH_MS)

    def clean(self) -> dict:
        """Each slider's errors, said once, on the slider. Its value, first value and first-touch
        time come from one gesture, so a slider left untouched misses all three: the participant
        has one thing to do ("Please set the Displeased – Pleased slider."), not three messages."""
        cleaned = super().clean()
        for name, _left, _right in protocol.SLIDERS:
            names = (name, f"{name}_first", f"{name}_touch_ms")
            if not any(n in self._errors for n in names):
                continue
            required = self.fields[name].error_messages["required"]
            messages: list[ValidationError] = []
            for n in names:
                for error in self._errors.pop(n, self.error_class()).as_data():
                    if error.code == "required":
                        error = ValidationError(required, code="required")
                    if all(e.messages != error.messages for e in messages):
                        messages.append(error)
                cleaned.pop(n, None)
            self._errors[name] = self.error_class(messages, renderer=self.renderer)
        return cleaned


class LikertForm(StepForm):
    """The two Likert items of Part B's second view."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        choices = [(value, self.wording[f"likert_choice.{value}"]) for value, _label in protocol.LIKERT_CHOICES]
        for name, _text in protocol.LIKERT_ITEMS:
            text = self.wording[f"likert.{name}"]
            self.fields[name] = forms.TypedChoiceField(
                label=text, choices=choices, coerce=int, widget=forms.RadioSelect,
                error_messages={"required": _("Please answer “%(item)s”.") % {"item": text}},
            )
