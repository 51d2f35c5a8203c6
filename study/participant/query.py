"""The participant of a code, with its study, in one SELECT written out once: the query that every
participant request (page, answer, animation, play) begins with.

Django's ORM compiles a queryset's SQL afresh on every evaluation. For
``Participant.objects.select_related("study").defer("plan").get(code=...)`` the compiling took a
quarter of the study server's CPU under load (``bench/load_study.py``, issue 6's load target),
ten times the query's own cost. No library caches a compiled Django query, so this module writes
that one SELECT from the models' own field lists once per database connection (one per server
thread), converts each value with the converters Django itself applies to the column
(``connection.ops.get_db_converters`` and the field's ``from_db_value``), and builds the
instances with ``Model.from_db`` as the ORM does.
The plan is left out (``study.participant.cache`` holds it); reading it stays deferred.
"""
from __future__ import annotations

from weakref import WeakKeyDictionary

from django.db import connections

from study.models import Participant, Study

LEFT_OUT = {"plan"}  # deferred: study.participant.cache reads it once per process

# Per database connection: (sql, participant names, study names, [(index, column, its converters)]).
_prepared: WeakKeyDictionary = WeakKeyDictionary()


def _prepare(connection) -> tuple:
    qn = connection.ops.quote_name
    p_fields = [f for f in Participant._meta.concrete_fields if f.attname not in LEFT_OUT]
    s_fields = list(Study._meta.concrete_fields)
    p_table, s_table = Participant._meta.db_table, Study._meta.db_table
    columns = [f.get_col(p_table) for f in p_fields] + [f.get_col(s_table) for f in s_fields]
    select = ", ".join(f"{qn(c.alias)}.{qn(c.target.column)}" for c in columns)
    study_fk = Participant._meta.get_field("study")
    sql = (f"SELECT {select} FROM {qn(p_table)} INNER JOIN {qn(s_table)} "
           f"ON ({qn(p_table)}.{qn(study_fk.column)} = {qn(s_table)}.{qn(Study._meta.pk.column)}) "
           f"WHERE {qn(p_table)}.{qn(Participant._meta.get_field('code').column)} = %s")
    converters = [(i, c, connection.ops.get_db_converters(c) + c.get_db_converters(connection))
                  for i, c in enumerate(columns)]
    return sql, [f.attname for f in p_fields], [f.attname for f in s_fields], [x for x in converters if x[2]]


def participant_by_code(code: str) -> Participant | None:
    """The participant of ``code`` with ``study`` loaded and ``plan`` deferred, None if there is none."""
    alias = Participant.objects.db
    connection = connections[alias]
    prepared = _prepared.get(connection)
    if prepared is None:
        prepared = _prepared[connection] = _prepare(connection)
    sql, p_names, s_names, converters = prepared
    with connection.cursor() as cursor:
        cursor.execute(sql, [code])
        row = cursor.fetchone()
    if row is None:
        return None
    values = list(row)
    for i, column, convert_all in converters:
        for convert in convert_all:
            values[i] = convert(values[i], column, connection)
    n = len(p_names)
    participant = Participant.from_db(alias, p_names, values[:n])
    participant.study = Study.from_db(alias, s_names, values[n:])
    return participant
