"""``python manage.py power``: simulated power of the paper's H1 and H2 contrasts."""
from django.core.management.base import BaseCommand, CommandError

from analysis.power import run_power, unresolved_statement, write_power


def _numbers(text: str) -> list[int]:
    try:
        return [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise CommandError(f"--participants: expected comma-separated integers, got {text!r}") from None


class Command(BaseCommand):
    help = ("Simulate studies with the paper's effect sizes, run the Part B analysis on each and report "
            "the power to support each contrast of H1 and H2 (table, figure, JSON).")

    def add_arguments(self, parser):
        parser.add_argument("--participants", default="10,20,40,80", help="comma-separated study sizes (default 10,20,40,80)")
        parser.add_argument("--reps", type=int, default=500, help="simulated studies per size (default 500)")
        parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
        parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
        parser.add_argument("--out", default="out/power", help="directory for power.json/.csv/.tex/.md/.png (default out/power)")

    def handle(self, *args, **o):
        try:
            result = run_power(_numbers(o["participants"]), o["reps"], seed=o["seed"], jobs=o["jobs"])
        except ValueError as exc:
            raise CommandError(str(exc)) from None
        paths = write_power(result, o["out"])
        self.stdout.write(unresolved_statement(result))
        self.stdout.write(f"wrote {', '.join(str(p) for p in paths)} in {result['elapsed_s']:.1f} s")
