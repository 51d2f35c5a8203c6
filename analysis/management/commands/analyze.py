"""``python manage.py analyze``: the paper's analysis of a study, written as a report."""
import tempfile

from django.core.management.base import BaseCommand, CommandError

from analysis.attention import exclude_failed_attention
from analysis.effect_sizes import DEFAULT_DRAWS
from analysis.equivalence import DEFAULT_BOUND
from analysis.flags import FLAG_CODES, exclude_flagged, parse_kinds
from analysis.io import StudyDataError
from analysis.mixed import GODSPEED_NAGQ
from analysis.report import DEMO_STUDY, analyze


class Command(BaseCommand):
    help = ("Run the paper's statistics on a study and write results.json, report.md, report.html, "
            "tables/ (CSV and LaTeX) and figures/ (PNG, SVG, PDF) into --out.")

    def add_arguments(self, parser):
        source = parser.add_mutually_exclusive_group(required=True)
        source.add_argument("--input", help="a directory in the study data format (../shared/study-data-format.md)")
        source.add_argument("--study", help="the name of a study in this database (exported, then analysed)")
        source.add_argument("--demo", action="store_true", help=f"the simulated demo study in {DEMO_STUDY}")
        parser.add_argument("--out", default="out/analysis", help="report directory (default: out/analysis)")
        parser.add_argument("--ci", choices=("profile", "wald"), default="profile",
                            help="95 %% intervals of the ordinal models: profile likelihood (default) or Wald")
        parser.add_argument("--jobs", type=int, default=2, help="processes drawing the figures (default 2)")
        parser.add_argument("--nagq", type=int, default=1,
                            help="quadrature nodes of the mixed ordinal models: 1 = Laplace (R's default), "
                                 "more = adaptive Gauss-Hermite (default 1), for the Likert items")
        parser.add_argument("--godspeed-nagq", type=int, default=GODSPEED_NAGQ,
                            help="quadrature nodes of the Godspeed mixed ordinal models (default "
                                 f"{GODSPEED_NAGQ}: Laplace is poor with four medians per participant)")
        parser.add_argument("--equivalence-bound", type=float, default=DEFAULT_BOUND,
                            help=f"H3's equivalence bound in Godspeed scale points, for the TOST "
                                 f"(default {DEFAULT_BOUND:g})")
        parser.add_argument("--boot-draws", type=int, default=DEFAULT_DRAWS,
                            help=f"bootstrap resamples of participants for the eta squared CIs (default {DEFAULT_DRAWS})")
        parser.add_argument("--seed", type=int, default=0,
                            help="seed of the bootstrap (default 0): the same seed gives the same intervals")
        parser.add_argument("--authors-coding", action="store_true",
                            help="fit the ordinal models as the authors' R scripts do (ordered-factor "
                                 "polynomial contrasts; half-point medians recoded to ranks, ranks above 5 "
                                 "dropped), to compare with the paper's tables; see docs/analysis-vs-authors.md")
        parser.add_argument("--exclude-failed-attention", action="store_true",
                            help="leave out participants who failed an attention check (attention.csv), each listed")
        parser.add_argument("--exclude-flagged", metavar="KIND,...", default=None,
                            help="leave out participants with any of these data-quality flags (participants.csv's "
                                 f"flags), each listed: {', '.join(FLAG_CODES)}")

    def handle(self, *args, **o):
        try:
            with tempfile.TemporaryDirectory() as tmp:
                source = DEMO_STUDY if o["demo"] else o["input"] or self._export(o["study"], f"{tmp}/export")
                kinds = parse_kinds(o["exclude_flagged"]) if o["exclude_flagged"] is not None else None
                if o["exclude_failed_attention"]:
                    source = self._exclude(exclude_failed_attention, source, f"{tmp}/attention-checked")
                if kinds:
                    source = self._exclude(exclude_flagged, source, f"{tmp}/flag-checked", kinds)
                paths = analyze(source, o["out"], ci=o["ci"], jobs=o["jobs"], nagq=o["nagq"], godspeed_nagq=o["godspeed_nagq"],
                                equivalence_bound=o["equivalence_bound"], boot_draws=o["boot_draws"],
                                seed=o["seed"], authors_coding=o["authors_coding"])
        except (StudyDataError, ValueError) as exc:
            raise CommandError(str(exc)) from None
        left = paths.get("left_out", {})
        self.stdout.write(f"left out {left.get('bot', 0)} bot(s) and {left.get('preview', 0)} preview(s) "
                          f"(participants.csv kind; the report's notes name them)")
        self.stdout.write(f"wrote {paths['html']}, {paths['markdown']}, {paths['results']}, "
                          f"{paths['tables']}/ and {paths['figures']}/ in {paths['elapsed_s']:.1f} s")

    def _exclude(self, rule, source: str, target: str, *args) -> str:
        """Apply an exclusion rule (a plain function of analysis/) to a copy; list whom it left out."""
        for line in rule(source, target, *args):
            self.stdout.write(line)
        return target

    def _export(self, name: str, directory: str) -> str:
        from study.export.responses import export_responses  # the only Django the analysis touches
        from study.models import Participant, find_study
        try:
            study = find_study(name)
        except LookupError as exc:  # none, or several experimenters' studies of that name
            raise CommandError(str(exc)) from None
        # Bots and previews too, marked by kind: the loader leaves them out and says how many.
        export_responses(study, directory, include=frozenset(k for k in Participant.Kind.values if k != "participant"))
        return directory
