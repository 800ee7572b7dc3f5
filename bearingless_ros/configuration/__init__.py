"""The configuration files: model and scenario YAML, validated and built.

- ``reading``: a file's text and YAML (size, encoding, structure, the
  `extends` chain and which file wrote each value);
- ``schema``: the spec language (``Number``, ``Record``, ...) that validates
  and renders ``docs/config.md``; ``limits``: every bound a file must keep;
- ``model_schema`` and ``aero_schema``: the model file's tables,
  ``validate_model`` and ``ModelConfig``; ``scenario``: the scenario file's
  table and reading it into an ``analyses.scenario.Scenario``;
- ``build``: a ``ModelConfig`` to the ``StructuralSystem``, its ``Inputs``
  and ``StaticOptions``;
- ``model_config``: ``load_config``; it re-exports the model file's names
  of the modules above under this long-standing import path;
- ``docs``: the text of ``docs/config.md``.

This layer sits above ``mechanics`` and ``analyses`` (it builds their
objects) and imports nothing above them (``test/project/test_layers.py``).
"""
