"""modelDescription.xml from a ModelDef: the one writer of FMU interfaces.

Both the pythonfmu FMUs and the native ones get their XML here; only the
CoSimulation attributes and the list of source files differ.
"""
from __future__ import annotations

import datetime
from typing import Iterable, Optional
from xml.dom.minidom import parseString
from xml.etree.ElementTree import Element, SubElement, tostring

from .variables import UNITS, ModelDef, Var

# What both builds of every model can do (pythonfmu behind the guard, and native C).
COSIMULATION = {
    "needsExecutionTool": "false",
    "canHandleVariableCommunicationStepSize": "true",
    "canInterpolateInputs": "false",
    "maxOutputDerivativeOrder": "0",
    "canRunAsynchronuously": "false",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canNotUseMemoryManagementFunctions": "true",
    "canGetAndSetFMUstate": "true",
    "canSerializeFMUstate": "true",
    "providesDirectionalDerivative": "false",
}

LOG_CATEGORIES = {
    "logStatusWarning": "Messages with fmi2Warning status.",
    "logStatusError": "Messages with fmi2Error status: refused values, bad calls.",
    "logStatusFatal": "Messages with fmi2Fatal status.",
    "logAll": "All messages.",
}


def _fmt(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _used_units(defn: ModelDef) -> list[str]:
    return sorted({v.unit for v in defn.variables if v.unit is not None})


def _scalar(var: Var, vr: int) -> Element:
    attrib = {
        "name": var.name,
        "valueReference": str(vr),
        "description": var.description,
        "causality": var.causality,
        "variability": var.variability,
    }
    if var.causality == "output":
        attrib["initial"] = "calculated"
    elif var.causality == "parameter":
        attrib["initial"] = "exact"
    sv = Element("ScalarVariable", attrib)
    typ = {}
    if var.unit is not None:
        typ["unit"] = var.unit
    if var.display_unit is not None:
        typ["displayUnit"] = var.display_unit
    if var.min is not None:
        typ["min"] = _fmt(var.min)
    if var.max is not None:
        typ["max"] = _fmt(var.max)
    if var.causality != "output":
        typ["start"] = _fmt(var.start)
    SubElement(sv, var.type, typ)
    return sv


def model_description(
    defn: ModelDef,
    cosimulation: dict[str, str],
    generation_tool: str,
    source_files: Iterable[str] = (),
    date: Optional[datetime.datetime] = None,
) -> Element:
    """The whole modelDescription.xml of `defn` as an Element."""
    date = date or datetime.datetime.now(datetime.timezone.utc)
    root = Element(
        "fmiModelDescription",
        {
            "fmiVersion": "2.0",
            "modelName": defn.name,
            "guid": defn.guid,
            "description": defn.description,
            "author": "adxl-fmu contributors",
            "version": defn.version,
            "license": "MIT",
            "generationTool": generation_tool,
            "generationDateAndTime": date.isoformat(timespec="seconds").replace("+00:00", "Z"),
            "variableNamingConvention": "flat",
            "numberOfEventIndicators": "0",
        },
    )
    cs = SubElement(root, "CoSimulation", {"modelIdentifier": defn.name, **cosimulation})
    sources = list(source_files)
    if sources:
        files = SubElement(cs, "SourceFiles")
        for name in sources:
            SubElement(files, "File", {"name": name})

    units = SubElement(root, "UnitDefinitions")
    for name in _used_units(defn):
        unit = SubElement(units, "Unit", {"name": name})
        base = UNITS[name]
        if base is not None:
            exps, factor, offset = base
            attrib = {k: str(e) for k, e in exps.items()}
            if factor != 1.0:
                attrib["factor"] = repr(factor)
            if offset != 0.0:
                attrib["offset"] = repr(offset)
            SubElement(unit, "BaseUnit", attrib)

    cats = SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES.items():
        SubElement(cats, "Category", {"name": name, "description": text})

    SubElement(
        root,
        "DefaultExperiment",
        {
            "startTime": _fmt(defn.start_time),
            "stopTime": _fmt(defn.stop_time),
            "tolerance": _fmt(defn.tolerance),
            "stepSize": _fmt(defn.step_size),
        },
    )

    mv = SubElement(root, "ModelVariables")
    index = {}
    for vr, var in enumerate(defn.variables):
        mv.append(_scalar(var, vr))
        index[var.name] = vr + 1  # ModelStructure indices are 1-based

    ms = SubElement(root, "ModelStructure")
    outputs = defn.names("output")
    if outputs:
        out = SubElement(ms, "Outputs")
        for name in outputs:
            deps = defn.output_dependencies.get(name, ())
            attrib = {"index": str(index[name]), "dependencies": " ".join(str(index[d]) for d in deps)}
            if deps:
                attrib["dependenciesKind"] = " ".join("dependent" for _ in deps)
            SubElement(out, "Unknown", attrib)
        init = SubElement(ms, "InitialUnknowns")
        for name in outputs:
            # no dependencies attribute: depends on every start value (settled filter)
            SubElement(init, "Unknown", {"index": str(index[name])})
    return root


def to_bytes(root: Element) -> bytes:
    return parseString(tostring(root, "UTF-8")).toprettyxml(indent="  ", encoding="UTF-8")
