"""Library versions: generated stimuli belong to one (keyed by checkpoint and sampling settings),
and a study keeps its own, so importing a new checkpoint's library never changes a running study.

An existing database's generated stimuli become its first version (keyed by the checkpoint
SHA-256 they carry, with the paper's sampling: the only one the generator had), and every
existing study is attached to it. Nothing else changes: no stimulus, plan, presentation or body.
"""
import json

import django.db.models.deletion
import django.utils.timezone
from django.db import migrations, models

# study.models.stimulus.library_key / library_label when this migration was written.
SAMPLING = {"steps": "radius"}


def _key(checkpoint: str, sampling: dict) -> str:
    return f"{checkpoint}/{json.dumps(sampling, sort_keys=True, separators=(',', ':'))}"


def first_version(apps, schema_editor):
    Stimulus, Study = apps.get_model("study", "Stimulus"), apps.get_model("study", "Study")
    LibraryVersion = apps.get_model("study", "LibraryVersion")
    generated = Stimulus.objects.filter(kind="generated")
    checkpoints = sorted(set(generated.values_list("checkpoint", flat=True)))
    if checkpoints:
        sampling = dict(SAMPLING)
        if len(checkpoints) == 1:
            checkpoint = checkpoints[0]
        else:  # stimuli re-imported one by one from several checkpoints: one version, as the studies used it
            checkpoint, sampling["checkpoints"] = "", checkpoints
        imported_at = generated.aggregate(at=models.Min("imported_at"))["at"] or django.utils.timezone.now()
        name = f"CVAE {checkpoint[:8]}…" if checkpoint else f"CVAE {len(checkpoints)} checkpoints"
        version = LibraryVersion.objects.create(
            key=_key(checkpoint, sampling), checkpoint=checkpoint, sampling=sampling, imported_at=imported_at,
            label=f"{name} · steps by radius · imported {imported_at:%Y-%m-%d}")
        # update(), not save(): Stimulus.imported_at (auto_now) keeps its value.
        generated.update(library=version)
        Study.objects.update(library=version)


def refuse_several_versions(apps, schema_editor):
    Stimulus = apps.get_model("study", "Stimulus")
    duplicated = Stimulus.objects.values("animation").annotate(n=models.Count("id")).filter(n__gt=1)
    if duplicated.exists():
        raise RuntimeError(
            f"cannot unapply study.0004: {duplicated.count()} stimulus ids are stored in several library versions "
            f"(e.g. {duplicated.first()['animation']}), and before 0004 an id was stored once")


class Migration(migrations.Migration):

    dependencies = [
        ('study', '0003_served_animations'),
    ]

    operations = [
        migrations.CreateModel(
            name='LibraryVersion',
            fields=[
                ('id', models.BigAutoField(auto_created=True, primary_key=True, serialize=False, verbose_name='ID')),
                ('key', models.CharField(editable=False, help_text='library_key(checkpoint, sampling).', max_length=300, unique=True)),
                ('checkpoint', models.CharField(help_text='SHA-256 of the generator checkpoint.', max_length=64)),
                ('sampling', models.JSONField(default=dict, help_text='Sampling settings, e.g. {"steps": "radius"}.')),
                ('label', models.CharField(help_text='What the experimenter reads when choosing a version.', max_length=200)),
                ('checkpoint_file', models.CharField(blank=True, help_text="The checkpoint's path at import.", max_length=500)),
                ('imported_at', models.DateTimeField(default=django.utils.timezone.now)),
            ],
            options={
                'ordering': ['-imported_at', '-pk'],
            },
        ),
        migrations.AlterField(
            model_name='stimulus',
            name='animation',
            field=models.CharField(help_text='Stimulus id, e.g. Happy_4 or gen_neutral_high_LD3_5.', max_length=100),
        ),
        migrations.AddField(
            model_name='stimulus',
            name='library',
            field=models.ForeignKey(blank=True, help_text='Generated: the library version it belongs to; designed: none.', null=True, on_delete=django.db.models.deletion.PROTECT, related_name='stimuli', to='study.libraryversion'),
        ),
        migrations.AddField(
            model_name='study',
            name='library',
            field=models.ForeignKey(blank=True, help_text="The generated stimuli's library version, kept for the study's life; empty: the newest with the paper's sampling when the study is created (or, if none was imported yet, at its first start).", null=True, on_delete=django.db.models.deletion.PROTECT, related_name='studies', to='study.libraryversion'),
        ),
        migrations.RunPython(first_version, refuse_several_versions),
        migrations.AddConstraint(
            model_name='stimulus',
            constraint=models.UniqueConstraint(fields=('library', 'animation'), name='stimulus_once_per_library'),
        ),
        migrations.AddConstraint(
            model_name='stimulus',
            constraint=models.UniqueConstraint(condition=models.Q(('library__isnull', True)), fields=('animation',), name='designed_stimulus_once'),
        ),
        migrations.AddConstraint(
            model_name='stimulus',
            constraint=models.CheckConstraint(condition=models.Q(models.Q(('kind', 'designed'), ('library__isnull', True)), models.Q(('kind', 'generated'), ('library__isnull', False)), _connector='OR'), name='generated_stimulus_in_a_library'),
        ),
    ]
