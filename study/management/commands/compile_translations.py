"""python manage.py compile_translations [--locale-dir DIR] [--strict]"""
from django.conf import settings
from django.core.management.base import BaseCommand, CommandError

from study.wording.catalogues import TranslationError, compile_all


class Command(BaseCommand):
    help = "Compile the translation catalogues (locale/<language>/LC_MESSAGES/django.po) to .mo files."

    def add_arguments(self, parser):
        parser.add_argument("--locale-dir", default=str(settings.LOCALE_PATHS[0]),
                            help="Directory holding <language>/LC_MESSAGES/django.po (default: settings.LOCALE_PATHS[0]).")
        parser.add_argument("--strict", action="store_true",
                            help="Fail when a catalogue has an untranslated or fuzzy message.")

    def handle(self, *args, **options):
        try:
            results = compile_all(options["locale_dir"])
        except (TranslationError, OSError) as exc:
            raise CommandError(str(exc)) from None
        incomplete = []
        for r in results:
            state = "compiled" if r.written else "up to date"
            if options["verbosity"] >= 1:
                self.stdout.write(f"{r.mo}: {state}, {r.messages} messages, {len(r.untranslated)} untranslated, {len(r.fuzzy)} fuzzy")
            if r.untranslated or r.fuzzy:
                incomplete.append(f"{r.po}: " + "; ".join(repr(m) for m in (r.untranslated + r.fuzzy)[:5]))
        if incomplete and options["strict"]:
            raise CommandError("incomplete catalogues (shown in English where untranslated):\n" + "\n".join(incomplete))
