"""The ``guidance`` section of a scenario built from the registered guidance laws
(:mod:`controllers.registry`).

:func:`extend_guidance_settings` adds a ``guidance.<name>`` section to the shipped
``GuidanceSettings`` for every plug-in law with a settings model, so its keys validate,
resolve into ``scenario.yaml`` and appear in ``harness schema`` like the shipped laws'; a
plug-in's tunable keys join :data:`harness.guidance_gains.TUNABLE` (``harness tune``,
``guidance.baseline_gains``, the aircraft's ``guidance.yaml``) with a ``filled`` record as
the shipped tunable laws have.
"""

from __future__ import annotations

import logging
import sys
from typing import Any, Literal, Optional

from pydantic import BaseModel, Field, create_model

log = logging.getLogger(__name__)

#: The ``guidance`` sections added for plug-in laws (left out of a resolved scenario that
#: neither flies nor sets them, :meth:`harness.scenario.Scenario.resolved_dict`).
PLUGIN_SECTIONS: set[str] = set()


def _record_model(law: Any, base: type[BaseModel]) -> type[BaseModel]:
    """The ``filled`` record of a tunable plug-in law: the source and each filled key."""
    keys = {k: (Optional[float], Field(None, description=f"The `{k}` filled in (not set: the scenario gave it)."))
            for k in law.tunable}
    doc = f"What `guidance.baseline_gains` filled in for `{law.name}`: the source and the value of each key it filled."
    return create_model(f"Filled_{law.name}", __base__=base, __module__=base.__module__, __doc__=doc,
                        source=(Literal["tuned", "px4"], Field(description="Where the values came from: `tuned` "
                                "(the aircraft's `guidance.yaml`) or `px4` (the defaults of the law's settings).")),
                        **keys)


def _section_model(law: Any, model: type[BaseModel], record: type[BaseModel] | None, module: str) -> type[BaseModel]:
    """The plug-in's settings model refusing unknown keys (as every scenario section does),
    with the ``filled`` record of its tuned keys when it has some."""
    name = f"Settings_{law.name}"
    ns: dict[str, Any] = {"__module__": module, "__doc__": model.__doc__ or law.description, "__qualname__": name,
                          "model_config": {**model.model_config, "extra": "forbid"}}
    if record is not None and "filled" not in model.model_fields:
        ns["__annotations__"] = {"filled": Optional[record]}
        ns["filled"] = Field(None, description="Written in a resolved `scenario.yaml`: which tuned keys were filled "
                             "in from `guidance.baseline_gains`, from where, and their values (docs/tuning.md). "
                             "Leave it out of your own files.")
    return type(model)(name, (model,), ns)


def extend_guidance_settings(base: type[BaseModel], record_base: type[BaseModel],
                             filled_types: dict[str, type[BaseModel]]) -> type[BaseModel]:
    """``base`` (the shipped ``GuidanceSettings``) with a section per registered plug-in law
    (``base`` itself when there is none). Tunable plug-ins are added to ``TUNABLE``,
    ``REFERENCE_NAME`` and ``filled_types`` (their ``filled`` record model)."""
    from controllers.registry import laws, mark_failed
    from harness.guidance_gains import REFERENCE_NAME, TUNABLE

    fields: dict[str, Any] = {}
    for law in list(laws().values()):
        if law.name in base.model_fields:
            continue  # a shipped law: GuidanceSettings declares its section
        try:
            model = law.settings_model()
            if model is None:
                continue
            record = _record_model(law, record_base) if law.tunable else None
            section = _section_model(law, model, record, base.__module__)
        except Exception as e:  # noqa: BLE001 - a broken plug-in must not stop the others
            mark_failed(law.name, f"settings: {type(e).__name__}: {e}")
            continue
        fields[law.name] = (section, Field(default_factory=section, description=(
            f"Settings of the `{law.name}` controller{': ' + law.description if law.description else ''} "
            f"(plug-in: {law.origin}).")))
        for cls in (section, record):  # where pickle (a campaign's workers) looks them up: harness.scenario
            if cls is not None:
                setattr(sys.modules[base.__module__], cls.__name__, cls)
        PLUGIN_SECTIONS.add(law.name)
        if record is not None:
            TUNABLE[law.name] = tuple(law.tunable)
            REFERENCE_NAME.setdefault(law.name, f"the {model.__name__} defaults")
            filled_types[law.name] = record
    if not fields:
        return base
    return create_model(base.__name__, __base__=base, __module__=base.__module__, __doc__=base.__doc__, **fields)

