"""The Django admin for what the experimenter pages do not cover: stimuli, studies, participants.

Read-only where an edit would corrupt data: stimuli and library versions (their frames and hashes
are what participants saw), a study's seed, counts, protocol, consent and library version once a
participant has started (plans are drawn from them), participants' progress and demographics,
and every answer, trial, presentation and play (answers are final; the admin cannot add, change
or delete them). The exclusion of a participant, with its reason, stays editable.

The admin is for superusers only (``python manage.py createsuperuser``): it shows every
experimenter's studies. Experimenters work on the experimenter pages, which show only their own
studies and cover everything they need (studies, links, dashboard, each participant's plan and
answers, exclusions, the export); a staff account that is not a superuser is refused here like
an anonymous one.
"""
from __future__ import annotations

from django.contrib import admin

from study.models import GodspeedAnswer, LibraryVersion, Participant, Play, Presentation, RobotLock, Stimulus, Study
from study.models import Trial


def superusers_only(request) -> bool:
    """The admin site's permission check: an active superuser."""
    return request.user.is_active and request.user.is_superuser


admin.site.has_permission = superusers_only


class ReadOnlyAdmin(admin.ModelAdmin):
    """View only: no add, no change, no delete."""

    def has_add_permission(self, request, obj=None) -> bool:
        return False

    def has_change_permission(self, request, obj=None) -> bool:
        return False

    def has_delete_permission(self, request, obj=None) -> bool:
        return False


class ReadOnlyInline(admin.TabularInline):
    extra = 0
    can_delete = False
    show_change_link = False

    def has_add_permission(self, request, obj=None) -> bool:
        return False

    def has_change_permission(self, request, obj=None) -> bool:
        return False


@admin.register(LibraryVersion)
class LibraryVersionAdmin(ReadOnlyAdmin):
    list_display = ["label", "checkpoint", "sampling", "imported_at"]


@admin.register(Stimulus)
class StimulusAdmin(ReadOnlyAdmin):
    list_display = ["animation", "kind", "library", "source", "v_cond", "a_cond", "radius", "axis", "longitude", "n_frames"]
    list_filter = ["kind", "library", "v_cond", "a_cond", "axis"]
    search_fields = ["animation", "source"]
    exclude = ["animation_json"]  # the frames: long, and shown by the robot viewer instead


@admin.register(Study)
class StudyAdmin(admin.ModelAdmin):
    list_display = ["name", "owner", "robot_address", "seed", "protocol_version", "library", "created_at"]
    search_fields = ["name"]
    # Plans are drawn from these, and the export states the wording read (wording.csv): frozen
    # once any participant (a person: previews and bots freeze nothing) has started.
    frozen_when_started = ["seed", "counts", "protocol_version", "consent_text", "library", "language", "wording"]
    # Edited on the experimenter's online settings page (study.online.forms), which checks them together.
    online_fields = ["open_link", "open_link_closed", "participant_cap", "id_parameters", "abandon_after_minutes", "completion_url",
                     "completion_code", "attention_checks"]

    def get_readonly_fields(self, request, obj=None):
        fields = ["created_at", *self.online_fields]
        if obj is not None and obj.started_participants().exists():
            fields += self.frozen_when_started
        return fields

    def has_delete_permission(self, request, obj=None) -> bool:
        return obj is None or not obj.started_participants().exists()


class TrialInline(ReadOnlyInline):
    model = Trial
    fields = ["part", "set", "position", "kind", "stimulus", "shown_at", "rated_at", "answered_at",
              "valence", "arousal", "dominance", "attention", "emotion", "plays_rating", "plays_likert"]
    readonly_fields = fields


@admin.register(Participant)
class ParticipantAdmin(admin.ModelAdmin):
    list_display = ["code", "study", "kind", "status", "step", "started_at", "completed_at", "excluded"]
    list_filter = [("study", admin.RelatedOnlyFieldListFilter), "kind", "status", "excluded"]
    search_fields = ["code", "completion_code"]
    fields = ["study", "code", "kind", "completion_code", "status", "step", "plan", "created_at", "started_at",
              "completed_at", "last_seen_at", "consented_at", "sex", "age", "robot_experience",
              "excluded", "exclusion_reason"]
    inlines = [TrialInline]

    def get_readonly_fields(self, request, obj=None):
        # Everything but the exclusion; participants are created on the experimenter pages.
        return [f for f in self.fields if f not in ("excluded", "exclusion_reason")]

    def has_add_permission(self, request) -> bool:
        return False

    def has_delete_permission(self, request, obj=None) -> bool:
        # A participant who has started has answers; deleting them would lose data silently.
        # Previews and bots are test traffic: the dashboard deletes them too.
        return obj is None or obj.status == Participant.Status.NEW or obj.kind != Participant.Kind.PARTICIPANT


@admin.register(Trial)
class TrialAdmin(ReadOnlyAdmin):
    list_display = ["participant", "part", "set", "position", "kind", "stimulus", "rated_at", "answered_at"]
    list_filter = ["part", "kind"]
    search_fields = ["participant__code"]


@admin.register(GodspeedAnswer)
class GodspeedAnswerAdmin(ReadOnlyAdmin):
    list_display = ["trial", "scale", "item", "score", "answered_at"]
    list_filter = ["scale", "item"]
    search_fields = ["trial__participant__code"]


@admin.register(Presentation)
class PresentationAdmin(ReadOnlyAdmin):
    list_display = ["participant", "part", "set", "position", "stimulus"]
    search_fields = ["participant__code"]


@admin.register(Play)
class PlayAdmin(ReadOnlyAdmin):
    list_display = ["participant", "trial", "phase", "stimulus", "robot", "started_at", "ended_at", "completed", "tab_hidden", "reason"]
    list_filter = ["completed", "tab_hidden", "robot", "phase"]
    search_fields = ["participant__code"]


@admin.register(RobotLock)
class RobotLockAdmin(ReadOnlyAdmin):
    list_display = ["robot", "play", "expires_at"]

