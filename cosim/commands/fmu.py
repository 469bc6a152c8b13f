"""`cosim fmu build|info|validate`: the GapFinderSNN FMUs (FMI 3.0 and 2.0 co-simulation, build/fmu/)."""

from __future__ import annotations

import argparse
import re
import subprocess
import zipfile
from pathlib import Path

from cosim import fmu_paths, paths
from cosim.errors import UserError
from cosim.rundir import check_path

KINDS = tuple(fmu_paths.FMU_FILES)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("fmu", help="build, describe and validate the FMUs", description=__doc__)
    actions = p.add_subparsers(dest="action", required=True)
    build = actions.add_parser("build", help="build both FMUs and print their paths (FMI 3.0 first)")
    build.set_defaults(func=run_build)
    for name, func, text in (("info", run_info, "print the variable table of an FMU"),
                             ("validate", run_validate, "fmpy validation and XSD check of the FMUs")):
        q = actions.add_parser(name, help=text)
        q.add_argument("kind", nargs="*", help=f"which FMUs: {', '.join(KINDS)} (default: both)")
        q.add_argument("--file", type=Path, help="an .fmu file instead of the built ones")
        q.set_defaults(func=func)
        if name == "info":
            q.add_argument("--markdown", action="store_true",
                           help="print the variable table of the FMI 3.0 FMU as Markdown (as in docs/fmu.md)")


def _targets(args: argparse.Namespace) -> list[Path]:
    if args.file is not None:
        if args.kind:
            raise UserError("give either kinds or --file, not both")
        check_path(args.file, "--file")
        if not args.file.is_file():
            raise UserError(f"--file must be an existing .fmu file (got {str(args.file)!r})")
        return [_check_fmu(args.file)]
    for kind in args.kind:
        if kind not in KINDS:
            raise UserError(f"kind must be one of {', '.join(KINDS)} (got {kind!r})")
    return [fmu_paths.fmu_path(kind) for kind in (args.kind or KINDS)]


def _check_fmu(path: Path) -> Path:
    """An FMU the readers below can open: a zip archive with the modelDescription.xml of FMI 2.0 or 3.0."""
    from lxml import etree

    name = str(path)
    try:
        with zipfile.ZipFile(path) as archive:
            text = archive.read("modelDescription.xml")
    except zipfile.BadZipFile:
        raise UserError(f"--file must be an FMU, a zip archive (got {name!r}, which is not one)") from None
    except KeyError:
        raise UserError(f"--file must be an FMU with a modelDescription.xml (got {name!r}, which has none)") from None
    try:
        root = etree.fromstring(text, etree.XMLParser(resolve_entities=False, no_network=True))
    except etree.XMLSyntaxError as err:
        raise UserError(f"--file must be an FMU with an XML modelDescription.xml (got {name!r}: {err})") from None
    version = root.get("fmiVersion", "")
    if not version.startswith(("2.", "3.")):
        raise UserError(f"--file must be an FMI 2.0 or 3.0 FMU (got {name!r}, fmiVersion {version!r})")
    return path


def _model_description(path: Path) -> object:
    import fmpy

    try:
        return fmpy.read_model_description(str(path))
    except Exception as err:  # FMPy raises plain Exceptions for what it cannot read
        reason = " ".join(str(err).split())  # FMPy's validation errors come as several lines
        raise UserError(f"--file {str(path)!r} has a model description FMPy cannot read ({reason})") from None


def run_build(args: argparse.Namespace) -> int:
    if not (paths.BUILD / "CMakeCache.txt").exists():
        raise UserError(f"no CMake build at {paths.BUILD}: run ./setup.sh first")
    result = subprocess.run(["cmake", "--build", str(paths.BUILD), "--target", fmu_paths.CMAKE_TARGET],
                            capture_output=True, text=True)
    if result.returncode != 0:
        raise UserError(f"the FMU build failed:\n{result.stdout[-4000:]}{result.stderr[-2000:]}")
    for kind in KINDS:
        print(fmu_paths.fmu_path(kind))
    return 0


def _compact(names: list[str]) -> list[str]:
    """events.x[1] ... events.x[1000] -> one line events.x[1..1000]."""
    out, seen = [], {}
    for name in names:
        m = re.fullmatch(r"(.+)\[(\d+)\]", name)
        if m:
            base = m.group(1)
            if base not in seen:
                seen[base] = len(out)
                out.append([base, int(m.group(2)), int(m.group(2))])
            else:
                out[seen[base]][2] = int(m.group(2))
        else:
            out.append(name)
    return [f"{o[0]}[{o[1]}..{o[2]}]" if isinstance(o, list) else o for o in out]


FMI2_TYPES = {"Float64": "Real", "Int32": "Integer", "UInt32": "Integer", "UInt64": "Integer"}


def markdown_table(path: Path) -> str:
    """The variable table of an FMI 3.0 FMU with the FMI 2.0 types next to it."""
    import fmpy

    md = fmpy.read_model_description(str(path))
    by_vr = {v.valueReference: v for v in md.modelVariables}
    rows = ["| name | FMI 3.0 | FMI 2.0 | causality | unit | start | range | description |",
            "|---|---|---|---|---|---|---|---|"]
    for v in md.modelVariables:
        start = v.start or ""
        if " " in start:
            start = f"{start.split(' ')[0]} (each)"
        bounds = f"{v.min or ''} .. {v.max or ''}" if (v.min or v.max) else ""
        # FMI 2.0 has no independent variable, no structural parameters and no spike list (no arrays)
        fmi2_less = v.name == "time" or v.causality == "structuralParameter" or v.name.startswith("spikes.list_")
        fmi2 = "-" if fmi2_less else FMI2_TYPES[v.type]
        name = v.name
        if v.dimensions:
            name = f"{v.name}[{by_vr[v.dimensions[0].valueReference].name}]"
            fmi2 = "-" if fmi2_less else f"{fmi2} `{v.name}[1]`..`[1000]`"
        rows.append(f"| `{name}` | {v.type} | {fmi2} | {v.causality} | {v.unit or ''} | {start} | {bounds} | "
                    f"{v.description} |")
    return "\n".join(rows)


def run_info(args: argparse.Namespace) -> int:
    if args.markdown:
        if args.kind not in ([], ["fmi3"]) or args.file is not None:
            raise UserError("--markdown prints the table of the built FMI 3.0 FMU only")
        print(markdown_table(fmu_paths.fmu_path("fmi3")))
        return 0
    for path in _targets(args):
        md = _model_description(path)
        cs = md.coSimulation
        print(f"{path}\n  FMI {md.fmiVersion} co-simulation, model {md.modelName}, identifier {cs.modelIdentifier}")
        print(f"  instantiation token {md.guid}")
        internal = f"fixedInternalStepSize {cs.fixedInternalStepSize} s, " if md.fmiVersion.startswith("3") else ""
        print(f"  {internal}canHandleVariableCommunicationStepSize {cs.canHandleVariableCommunicationStepSize}, "
              f"FMU state get/set {cs.canGetAndSetFMUstate}, serialize {cs.canSerializeFMUstate}")
        ex = md.defaultExperiment
        print(f"  default experiment 0 .. {ex.stopTime} s, step {ex.stepSize} s")
        by_name = {v.name: v for v in md.modelVariables}
        print(f"  {'name':<28} {'type':<8} {'causality':<20} {'unit':<6} {'start':>10}  description")
        for name in _compact([v.name for v in md.modelVariables]):
            v = by_name.get(name) or by_name[name.split("[")[0] + "[1]"]
            start = (v.start or "").split(" ")[0] + (" ..." if v.start and " " in v.start else "")
            print(f"  {name:<28} {v.type:<8} {v.causality:<20} {v.unit or '':<6} {start:>10}  {v.description}")
    return 0


def xsd_problems(path: Path) -> list[str]:
    """modelDescription.xml (and sources/buildDescription.xml) against the FMI schemas shipped with fmpy."""
    import fmpy
    from lxml import etree

    schema_dir = Path(fmpy.__file__).parent / "schema"
    problems = []
    with zipfile.ZipFile(path) as archive:
        root = etree.fromstring(archive.read("modelDescription.xml"))
        version = root.get("fmiVersion", "")
        checks = [("modelDescription.xml", root, schema_dir / f"fmi{version[0]}" /
                   f"fmi{version[0]}ModelDescription.xsd")]
        if "sources/buildDescription.xml" in archive.namelist():
            checks.append(("sources/buildDescription.xml", etree.fromstring(archive.read("sources/buildDescription.xml")),
                           schema_dir / "fmi3" / "fmi3BuildDescription.xsd"))
    for name, tree, xsd in checks:
        schema = etree.XMLSchema(etree.parse(str(xsd)))
        if not schema.validate(tree):
            problems += [f"{name} line {e.line}: {e.message}" for e in schema.error_log]
    return problems


def run_validate(args: argparse.Namespace) -> int:
    from fmpy.validation import validate_fmu

    failed = 0
    for path in _targets(args):
        problems = list(validate_fmu(str(path))) + xsd_problems(path)
        print(f"{path}: {'valid (fmpy validate, XSD)' if not problems else f'{len(problems)} problems'}")
        for problem in problems:
            print(f"  {problem}")
        failed += bool(problems)
    return 1 if failed else 0
