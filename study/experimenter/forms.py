"""Forms of the experimenter pages: a new study, a batch of participant links, an exclusion, a
preview, the deletion of previews and bots."""
from __future__ import annotations

from django import forms
from django.conf import settings
from django.core.exceptions import ValidationError

from study import protocol
from study.checkbox import StrictBooleanField
from study.models import LibraryVersion, Participant, Study
from study.participant import plan

MAX_BATCH = 1000  # links per request: a recruiting platform's batch, not a denial of service

# The counts of ``study.protocol.Protocol`` a study may set, with their labels on the form.
COUNT_FIELDS = {
    "godspeed_animations": ("Animations per Godspeed series", "Parts A and C: designed and as many generated animations in each series"),
    "practice_trials": ("Practice trials", "before Part B"),
    "trials_per_cell": ("Part B trials per condition", "per v_cond x a_cond cell: 9 cells"),
}


class StudyForm(forms.ModelForm):
    """A study: its name, robot (virtual or a NAOqi address), seed, counts, the participants'
    language, consent text and the library version of its generated stimuli (kept for the study's life).

    The counts are one field each, defaulting to the paper's; together they are checked against
    the chosen stimulus library (``study.plan.count_errors``), so a study whose plans cannot be
    drawn is never created. Only the counts that differ from the paper's are stored."""

    class Meta:
        model = Study
        fields = ["name", "robot_address", "seed", "language", "consent_text", "library"]
        widgets = {"consent_text": forms.Textarea(attrs={"rows": 6, "cols": 80})}
        labels = {"library": "Stimulus library"}

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        paper = protocol.Protocol()
        for name, (label, help_text) in COUNT_FIELDS.items():
            self.fields[name] = forms.IntegerField(
                label=label, min_value=1, max_value=protocol.MAX_COUNT, initial=getattr(paper, name),
                help_text=f"{help_text}; the paper's: {getattr(paper, name)}.")
        # The counts first after the robot, as the protocol reads; the consent text last.
        order = ["name", "robot_address", "seed", *COUNT_FIELDS, "library", "language", "consent_text"]
        self.order_fields(order)
        # The participants' language (also on the wording page until someone starts); a form
        # posted without it gets the model's default, as before the field was on the form.
        self.fields["language"].required = False
        self.fields["language"].help_text = ("The language of the participants' pages. Any study can be previewed "
                                             "in every language from its dashboard.")
        field = self.fields["library"]
        default = LibraryVersion.objects.for_new_study()
        field.empty_label = f"the default: {default.label}" if default else "the default (none imported yet)"
        field.help_text = ("The generated animations' library version (checkpoint, sampling steps, import date). "
                           "The study keeps it: a library imported later never changes its stimuli.")

    def clean_language(self) -> str:
        return self.cleaned_data.get("language") or Study._meta.get_field("language").default

    def clean_name(self) -> str:
        # Only the experimenter's own studies are compared (the view sets the instance's owner):
        # another experimenter's names are neither refused nor revealed (issue 13).
        name = self.cleaned_data["name"]
        if Study.objects.filter(owner_id=self.instance.owner_id, name=name).exclude(pk=self.instance.pk).exists():
            raise ValidationError("You have a study named %(name)s already: choose another name.",
                                  code="duplicate_name", params={"name": name})
        return name

    def clean(self) -> dict:
        data = super().clean()
        if any(name not in data for name in COUNT_FIELDS):
            return data  # a count is missing or invalid: its own error says so
        counts = {name: data[name] for name in COUNT_FIELDS}
        pool = plan.Pool.from_database(data.get("library"))  # None: the default version
        if not pool.designed and not any(pool.generated.values()):
            self.add_error(None, ValidationError(
                "No stimuli are stored yet, so no study can run: import them first with "
                "`python manage.py quickstart --no-serve` (the dataset's 36 designed animations and the "
                "generated library).", code="no_library"))
        errors = plan.count_errors(pool, protocol.Protocol(**counts))
        for name, message in errors.items():  # name None: the counts together
            self.add_error(name, ValidationError(message, code="library_limit"))
        paper = protocol.Protocol()
        self.instance.counts = {k: v for k, v in counts.items() if v != getattr(paper, k)}
        return data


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
        field_classes = {"excluded": StrictBooleanField}

    def clean(self) -> dict:
        data = super().clean()
        reason = (data.get("exclusion_reason") or "").strip()
        if data.get("excluded") and not reason:
            raise ValidationError({"exclusion_reason": ValidationError(
                "give the reason for excluding this participant (it is written into the export)", code="reason")})
        data["exclusion_reason"] = reason if data.get("excluded") else ""
        return data


class PreviewForm(forms.Form):
    """Which of the study's languages to preview it in."""

    language = forms.ChoiceField(choices=settings.LANGUAGES)


class DeleteTestParticipantsForm(forms.Form):
    """Delete the study's previews and/or bots (never a person): the kinds, and a confirmation."""

    KINDS = [(Participant.Kind.PREVIEW, "previews"), (Participant.Kind.BOT, "bots")]
    kinds = forms.MultipleChoiceField(choices=KINDS, widget=forms.CheckboxSelectMultiple,
                                      initial=[k for k, _ in KINDS], label="Delete")
    confirm = forms.BooleanField(
        required=True, label="Yes, delete them with every answer and play they stored",
        error_messages={"required": "tick the box to confirm the deletion (it cannot be undone)"})
