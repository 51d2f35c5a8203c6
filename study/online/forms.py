"""The experimenter's settings form for online studies: the open link, its recruiting platform,
cap, abandonment and completion, and the attention checks (a form of its own, beside the
new-study form)."""
from __future__ import annotations

from django import forms
from django.core.exceptions import ValidationError
from django.db import IntegrityError, transaction

from study import protocol
from study.checkbox import StrictBooleanField
from study.models import Study

PRESET_CHOICES = [("prolific", "Prolific (PROLIFIC_PID, STUDY_ID, SESSION_ID)"), ("sona", "SONA (id)"),
                  ("mturk", "MTurk (workerId, assignmentId)"), ("custom", "Other: the parameters below")]


class OnlineSettingsForm(forms.ModelForm):
    """A study's online settings. The preset fills the id parameters; "custom" takes the
    comma-separated names typed in. The attention checks cannot change once a participant has
    started (their plans are drawn with them)."""

    preset = forms.ChoiceField(choices=PRESET_CHOICES, initial="prolific",
                               help_text="The recruiting platform, which names the link's query parameters.")
    id_parameters = forms.CharField(
        required=False, label="Id parameters",
        help_text="Custom platform only: comma-separated query parameter names; the first is the participant's id.")

    class Meta:
        model = Study
        fields = ["open_link", "open_link_closed", "participant_cap", "preset", "id_parameters", "abandon_after_minutes",
                  "completion_url", "completion_code", "attention_checks"]
        field_classes = {"open_link": StrictBooleanField, "open_link_closed": StrictBooleanField}

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        current = list(self.instance.id_parameters or [])
        preset = next((k for k, v in protocol.RECRUITMENT_PRESETS.items() if list(v) == current), "custom")
        self.initial.setdefault("preset", preset)
        self.initial["id_parameters"] = ", ".join(current)

    def clean_id_parameters(self) -> list[str]:
        preset = self.cleaned_data.get("preset")
        if preset in protocol.RECRUITMENT_PRESETS:
            return list(protocol.RECRUITMENT_PRESETS[preset])
        names = [n.strip() for n in (self.cleaned_data.get("id_parameters") or "").split(",") if n.strip()]
        try:
            protocol.check_id_parameters(names)
        except ValueError as exc:
            raise ValidationError(str(exc), code="id_parameters") from None
        return names

    def clean_attention_checks(self) -> int:
        n = self.cleaned_data["attention_checks"]
        study = self.instance
        if n != study.attention_checks and study.started_participants().exists():
            raise ValidationError("participants have started with the current attention checks (their plans are "
                                  "drawn); make a new study to change them", code="attention_started")
        if n > study.protocol.rating_trials:
            raise ValidationError(f"at most {study.protocol.rating_trials} attention checks (one after each Part B trial)",
                                  code="attention_max")
        return n

    def clean(self) -> dict:
        data = super().clean()
        if data.get("open_link") and not data.get("participant_cap"):
            self.add_error("participant_cap", ValidationError("an open link needs a cap of at least 1 participant",
                                                              code="cap"))
        # Study names are unique per experimenter, but /s/<name>/join/ names one study for everyone:
        # only one open link per name (an open link is public, so saying it is taken reveals nothing).
        if data.get("open_link") and Study.objects.filter(name=self.instance.name, open_link=True).exclude(
                pk=self.instance.pk).exists():
            self.add_error("open_link", self._taken())
        return data

    def _taken(self) -> ValidationError:
        return ValidationError("another study named %(name)s has an open link (/s/%(name)s/join/ must name one study): "
                               "make a study of another name for this one", code="open_link_taken",
                               params={"name": self.instance.name})

    def save_or_refuse(self) -> bool:
        """Save a valid form; False, with the form's error, when another study of the name opened
        its link between the check in ``clean`` and this save (the database's constraint
        ``one_open_link_per_name`` refuses it; nothing is saved)."""
        try:
            with transaction.atomic():
                self.save()
        except IntegrityError:
            self.instance.open_link = False  # what the database kept; the page shows the link as off
            self.add_error("open_link", self._taken())
            return False
        return True
