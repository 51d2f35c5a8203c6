"""python manage.py import_library [--checkpoint FILE] [--steps radius|constant]"""
from django.core.management.base import BaseCommand, CommandError

from generator.library_key import STEPS

from study.models import LibraryVersion
from study.stimuli.importer import StimulusError, import_generated


class Command(BaseCommand):
    help = ("Import the generated library of a checkpoint as a library version (once: again, nothing "
            "changes). New studies get the newest version with the paper's steps; existing studies keep theirs.")

    def add_arguments(self, parser):
        parser.add_argument("--checkpoint", default=None,
                            help="Generator checkpoint (default: the committed fixtures/cvae_rebl.pt).")
        parser.add_argument("--steps", choices=STEPS, default="radius",
                            help="Interpolation steps: 'radius' (the paper's 15/20/25 for radius 3/4/5, default) "
                                 "or 'constant' (the same at every radius, so larger radii move faster).")

    def handle(self, *args, **options):
        from generator.checkpoint import CheckpointError

        try:
            report = import_generated(options["checkpoint"], steps=options["steps"])
        except (StimulusError, CheckpointError) as exc:
            raise CommandError(str(exc)) from None
        self.stdout.write(str(report))
        default = LibraryVersion.objects.for_new_study()
        self.stdout.write(f"New studies get: {default.label if default else 'no library'}")
