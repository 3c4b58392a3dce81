"""Launchers: what ``mlagents-learn --env=envs/NAME`` starts, and the env specs they serve.

A launcher is two files written by :mod:`mlagents_modelreg.launchers.make_launcher`: the
script ``envs/NAME``, which runs the environment host with
:func:`mlagents_modelreg.launchers.factory.make_from_spec` as its factory, and the env spec
``envs/NAME.env.yaml`` (:mod:`mlagents_modelreg.launchers.spec`), which says what it serves.

Modules: ``spec`` (the spec file: schema, loading, errors), ``factory`` (the env a spec
describes), ``pettingzoo_groups`` (behaviours and teams of PettingZoo agents),
``make_launcher`` and ``describe`` (command lines), ``via_host`` (a launcher started as
mlagents-learn starts it).
"""
