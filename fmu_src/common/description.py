"""modelDescription.xml from a ModelDef: the one writer of FMU interfaces.

Both the pythonfmu FMUs and the native ones get their XML here; only the
CoSimulation attributes and the list of source files differ.  The FMI 3.0
FMUs get theirs (and sources/buildDescription.xml) from the same ModelDef by
model_description_fmi3: the same names, units, descriptions, ranges and
defaults, Real as Float64, Integer as Int32.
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


def _unit_definitions(root: Element, defn: ModelDef) -> None:
    """UnitDefinitions (the same in FMI 2.0 and 3.0): every unit the variables use."""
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


def _default_experiment(root: Element, defn: ModelDef) -> None:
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


def _root_attributes(
    defn: ModelDef, fmi_version: str, token: str, generation_tool: str, date: Optional[datetime.datetime]
) -> dict[str, str]:
    """The attributes of <fmiModelDescription> both versions write; `token` names the GUID's attribute."""
    date = date or datetime.datetime.now(datetime.timezone.utc)
    return {
        "fmiVersion": fmi_version,
        "modelName": defn.name,
        token: defn.guid,
        "description": defn.description,
        "author": "adxl-fmu contributors",
        "version": defn.version,
        "license": "MIT",
        "generationTool": generation_tool,
        "generationDateAndTime": date.isoformat(timespec="seconds").replace("+00:00", "Z"),
        "variableNamingConvention": "flat",
    }


def model_description(
    defn: ModelDef,
    cosimulation: dict[str, str],
    generation_tool: str,
    source_files: Iterable[str] = (),
    date: Optional[datetime.datetime] = None,
) -> Element:
    """The whole modelDescription.xml of `defn` as an Element."""
    root = Element(
        "fmiModelDescription",
        {**_root_attributes(defn, "2.0", "guid", generation_tool, date), "numberOfEventIndicators": "0"},
    )
    cs = SubElement(root, "CoSimulation", {"modelIdentifier": defn.name, **cosimulation})
    sources = list(source_files)
    if sources:
        files = SubElement(cs, "SourceFiles")
        for name in sources:
            SubElement(files, "File", {"name": name})

    _unit_definitions(root, defn)

    cats = SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES.items():
        SubElement(cats, "Category", {"name": name, "description": text})

    _default_experiment(root, defn)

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


# ---- FMI 3.0 ------------------------------------------------------------------------
# What the native FMI 3.0 FMUs can do (fmu_src/common/fmi3.c): FMI 2.0's COSIMULATION in FMI 3.0's words.
COSIMULATION_FMI3 = {
    "needsExecutionTool": "false",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canGetAndSetFMUState": "true",
    "canSerializeFMUState": "true",
    "providesDirectionalDerivatives": "false",
    "providesAdjointDerivatives": "false",
    "providesPerElementDependencies": "false",
    "canHandleVariableCommunicationStepSize": "true",
    "maxOutputDerivativeOrder": "0",
    "providesIntermediateUpdate": "false",
    "mightReturnEarlyFromDoStep": "false",
    "canReturnEarlyAfterIntermediateUpdate": "false",
    "hasEventMode": "false",
    "providesEvaluateDiscreteStates": "false",
}

FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
TIME_FMI3 = "time"  # the independent variable (value reference: the number of model variables, as fmi3.c reads it)


def _variable_fmi3(var: Var, vr: int) -> Element:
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
    if var.unit is not None:
        attrib["unit"] = var.unit
    if var.display_unit is not None:
        attrib["displayUnit"] = var.display_unit
    if var.min is not None:
        attrib["min"] = _fmt(var.min)
    if var.max is not None:
        attrib["max"] = _fmt(var.max)
    if var.causality != "output":
        attrib["start"] = _fmt(var.start)
    return Element(FMI3_TYPES[var.type], attrib)


def model_description_fmi3(defn: ModelDef, generation_tool: str, date: Optional[datetime.datetime] = None) -> Element:
    """The FMI 3.0 modelDescription.xml of `defn` (co-simulation): instantiationToken = the FMI 2.0 GUID."""
    root = Element("fmiModelDescription", _root_attributes(defn, "3.0", "instantiationToken", generation_tool, date))
    SubElement(root, "CoSimulation", {"modelIdentifier": defn.name, **COSIMULATION_FMI3})

    _unit_definitions(root, defn)

    cats = SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES.items():
        SubElement(cats, "Category", {"name": name, "description": text.replace("fmi2", "fmi3")})

    _default_experiment(root, defn)

    mv = SubElement(root, "ModelVariables")
    if TIME_FMI3 in defn.names():
        raise ValueError(f"{defn.name}: a variable is called {TIME_FMI3!r}, the name of FMI 3.0's independent variable")
    # FMI 3.0 wants the independent variable declared; it takes the value reference after the model's own
    SubElement(mv, "Float64", {"name": TIME_FMI3, "valueReference": str(len(defn.variables)), "causality": "independent",
                               "variability": "continuous", "description": "Simulation time (s)"})
    for vr, var in enumerate(defn.variables):
        mv.append(_variable_fmi3(var, vr))

    # FMI 3.0 names variables by value reference here (FMI 2.0: by 1-based index)
    ms = SubElement(root, "ModelStructure")
    outputs = defn.names("output")
    for name in outputs:
        deps = defn.output_dependencies.get(name, ())
        attrib = {"valueReference": str(defn.vr(name)), "dependencies": " ".join(str(defn.vr(d)) for d in deps)}
        if deps:
            attrib["dependenciesKind"] = " ".join("dependent" for _ in deps)
        SubElement(ms, "Output", attrib)
    for name in outputs:
        # no dependencies attribute: depends on every start value (settled filter)
        SubElement(ms, "InitialUnknown", {"valueReference": str(defn.vr(name))})
    return root


def build_description_fmi3(identifier: str, source_files: Iterable[str], language: str = "C11") -> Element:
    """sources/buildDescription.xml: how `fmpy compile` (or any importer) builds the FMI 3.0 binary."""
    root = Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = SubElement(root, "BuildConfiguration", {"modelIdentifier": identifier})
    files = SubElement(config, "SourceFileSet", {"language": language})
    for name in source_files:
        SubElement(files, "SourceFile", {"name": name})
    return root
