"""The experimenter's form for a study's language and its own wording of the protocol's strings
(``Study.language``, ``Study.wording``): one field per wording key, blank = the protocol's
wording in the study's language (shown as the field's placeholder)."""
from __future__ import annotations

from django import forms
from django.conf import settings
from django.core.exceptions import ValidationError
from django.utils import translation

from study import protocol
from study.models import Study
from study.wording import groups
from study.wording import texts as wording

# Keys whose wording is prose: a text area instead of a line.
PROSE = ("consent.text", "intro.", "debrief.about")


def field_name(key: str) -> str:
    """A form field's name for a wording key (dots are not allowed in HTML ids we address)."""
    return "w__" + key.replace(".", "__")


class StudyWordingForm(forms.Form):
    """A study's language and its overrides. ``clean`` returns the overrides as ``wording``."""

    language = forms.ChoiceField(choices=settings.LANGUAGES,
                                 help_text="The language of the participant's pages. It cannot change once a "
                                           "participant has started.")

    def __init__(self, *args, study: Study, frozen: bool = False, **kwargs) -> None:
        kwargs.setdefault("initial", {"language": study.language,
                                      **{field_name(k): v for k, v in study.wording.items()}})
        super().__init__(*args, **kwargs)
        self.study = study
        self.keys = list(wording.defaults())
        language = self.data.get("language") if self.is_bound else study.language
        with translation.override(language if language in dict(settings.LANGUAGES) else study.language):
            shown = wording.Wording(consent_text=study.consent_text)
            for key in self.keys:
                prose = key.startswith(PROSE)
                widget = forms.Textarea(attrs={"rows": 4 if key == "consent.text" else 2, "cols": 80}) if prose \
                    else forms.TextInput(attrs={"size": 60})
                widget.attrs["placeholder"] = shown[key]
                field = forms.CharField(required=False, strip=True, max_length=wording.max_length(key),
                                        label=key, widget=widget)
                field.key, field.default = key, shown[key]
                self.fields[field_name(key)] = field
        if frozen:  # shown, not editable (the view refuses a post)
            for field in self.fields.values():
                field.disabled = True

    def clean(self) -> dict:
        cleaned = super().clean()
        overrides = {key: cleaned[field_name(key)] for key in self.keys if cleaned.get(field_name(key))}
        # Overrides of answers no longer offered (protocol.LEGACY_WORDING) have no field: kept as stored.
        overrides.update({k: v for k, v in self.study.wording.items() if k in protocol.LEGACY_WORDING})
        try:
            wording.validate_overrides(overrides)
        except ValidationError as exc:
            # Each error names its key: put it on that key's field.
            for error in exc.error_list:
                key = (error.params or {}).get("key")
                self.add_error(field_name(key) if key in self.keys else None, error)
        cleaned["wording"] = overrides
        return cleaned

    def wording_fields(self) -> list:
        """The bound wording fields, in the protocol's order (for the template)."""
        return [self[field_name(key)] for key in self.keys]

    def wording_groups(self) -> list[dict]:
        """The bound fields grouped by the step where participants read them, each with its plain
        label and a preview of what participants read now (the override, else the default)."""
        out = []
        for group in groups.grouped(self.keys):
            rows = []
            for key in group.keys:
                bound = self[field_name(key)]
                text = (bound.value() or "").strip() or str(bound.field.default)
                rows.append({"field": bound, "key": key, "label": groups.label(key), "preview": groups.preview(text),
                             "overridden": bool((bound.value() or "").strip())})
            out.append({"title": group.title, "rows": rows,
                        "overrides": sum(r["overridden"] for r in rows)})
        return out
