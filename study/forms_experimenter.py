"""Forms of the experimenter pages: a new study, a batch of participant links, an exclusion."""
from __future__ import annotations

from django import forms
from django.core.exceptions import ValidationError

from study import protocol
from study.models import Participant, Study

MAX_BATCH = 1000  # links per request: a recruiting platform's batch, not a denial of service


class StudyForm(forms.ModelForm):
    """A study: its name, robot (virtual or a NAOqi address), seed, counts and consent text."""

    counts = forms.JSONField(
        required=False, initial=dict,
        help_text=f"Overrides of the paper's counts as JSON, e.g. {{\"trials_per_cell\": 2}}; keys: "
                  f"{', '.join(k for k in protocol.Protocol().as_dict() if k != 'version')}. Empty = the paper's.",
    )

    class Meta:
        model = Study
        fields = ["name", "robot_address", "seed", "counts", "consent_text"]
        widgets = {"consent_text": forms.Textarea(attrs={"rows": 6, "cols": 80})}

    def clean_name(self) -> str:
        # Only the experimenter's own studies are compared (the view sets the instance's owner):
        # another experimenter's names are neither refused nor revealed (issue 13).
        name = self.cleaned_data["name"]
        if Study.objects.filter(owner_id=self.instance.owner_id, name=name).exclude(pk=self.instance.pk).exists():
            raise ValidationError("You have a study named %(name)s already: choose another name.",
                                  code="duplicate_name", params={"name": name})
        return name

    def clean_counts(self) -> dict:
        counts = self.cleaned_data.get("counts") or {}
        if not isinstance(counts, dict):
            raise ValidationError("counts must be a JSON object such as {\"trials_per_cell\": 2}", code="counts")
        return counts


class ParticipantBatchForm(forms.Form):
    """How many participant links to create."""

    number = forms.IntegerField(min_value=1, max_value=MAX_BATCH, initial=10,
                                help_text=f"Links to create (1-{MAX_BATCH}), each with its completion code.")


class ExclusionForm(forms.ModelForm):
    """Mark a participant excluded (the reason is required and goes into the export) or include again."""

    class Meta:
        model = Participant
        fields = ["excluded", "exclusion_reason"]
        widgets = {"exclusion_reason": forms.TextInput(attrs={"size": 60})}

    def clean(self) -> dict:
        data = super().clean()
        reason = (data.get("exclusion_reason") or "").strip()
        if data.get("excluded") and not reason:
            raise ValidationError({"exclusion_reason": ValidationError(
                "give the reason for excluding this participant (it is written into the export)", code="reason")})
        data["exclusion_reason"] = reason if data.get("excluded") else ""
        return data
