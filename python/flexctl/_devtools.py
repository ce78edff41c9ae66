"""Configure/build CMake projects of a source checkout (used by the tests and bench/run.py).

Uses the cmake and ninja of the running Python environment when installed there (``pip install
.[test]``), and points the Eigen search at that environment's cmeel-eigen.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path


def tool(name: str) -> str | None:
    """Path of ``name`` next to this interpreter, else on PATH."""
    here = Path(sys.executable).parent / name
    if here.exists():
        return str(here)
    return shutil.which(name)


def cmake_build(source: Path, build: Path, options: dict[str, str] | None = None,
                build_type: str = "Release", targets: list[str] | None = None,
                prefix_path: list[Path] | None = None) -> Path:
    """Configure and build ``source`` into ``build``; raises CalledProcessError with the log on failure.
    ``prefix_path``: more CMAKE_PREFIX_PATH entries (searched first, e.g. an install prefix)."""
    cmake = tool("cmake")
    if cmake is None:
        raise FileNotFoundError("cmake not found: pip install cmake (it is in flexctl[test])")
    args = [cmake, "-S", str(source), "-B", str(build), f"-DCMAKE_BUILD_TYPE={build_type}",
            f"-DPython_EXECUTABLE={sys.executable}",
            "-DCMAKE_PREFIX_PATH=" + ";".join([*(str(p) for p in prefix_path or ()),
                                               *sorted({sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]})])]
    ninja = tool("ninja")
    if ninja and not (build / "CMakeCache.txt").exists():
        args += ["-G", "Ninja", f"-DCMAKE_MAKE_PROGRAM={ninja}"]
    for k, v in (options or {}).items():
        args.append(f"-D{k}={v}")
    env = dict(os.environ)
    _run(args, env)
    cmd = [cmake, "--build", str(build), "--parallel", str(os.cpu_count() or 2)]
    for t in targets or []:
        cmd += ["--target", t]
    _run(cmd, env)
    return build


def version() -> str:
    """flexctl's version, as the build reads it (pyproject: the regex over flexctl/__init__.py)."""
    from flexctl import __version__

    return __version__


def pybind11_cmake_dir() -> str:
    """pybind11's CMake package directory (pybind11 is in flexctl[test]: for builds of _core outside pip)."""
    import pybind11

    return pybind11.get_cmake_dir()


def cmake_install(build: Path, prefix: Path) -> Path:
    """``cmake --install build --prefix prefix``; returns the prefix."""
    cmake = tool("cmake")
    if cmake is None:
        raise FileNotFoundError("cmake not found: pip install cmake (it is in flexctl[test])")
    _run([cmake, "--install", str(build), "--prefix", str(prefix)], dict(os.environ))
    return prefix


def _run(cmd: list[str], env: dict[str, str]) -> None:
    proc = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if proc.returncode != 0:
        raise subprocess.CalledProcessError(proc.returncode, cmd, output=proc.stdout)


# -- the type stub of flexctl._core ---------------------------------------------------------------------------------
#
# pybind11 documents every argument as `object` (the bindings take handles and convert them themselves), so the
# stub takes the structure (classes, methods, overloads, argument names, defaults, properties, return types) from the
# runtime and the argument types of a Config's fields from the binding's own field table (Config._cpp, which
# python/bindings/fields.hpp writes: each field's kind, its choices, whether None is accepted and read back), for the
# Config and its controller alike; the few method arguments that are not fields are in the tables below, by name
# (or by (class, name)). Any other argument is array-like (a float, a sequence or an ndarray: what the converters
# accept). A new controller needs no entry. Regenerate:  python -m flexctl._devtools stub

_ARG_TYPES = {
    **dict.fromkeys(("f_d", "v", "x0", "state_bound", "tolerance", "u0"), "float"),
    **dict.fromkeys(("index", "k", "steps", "n"), "int"),
    ("ImpulseShaper", "x"): "float", ("Preisach", "u"): "float", ("Preisach", "x"): "float",
    "keep_learning": "bool", "out": "NDArray[np.float64]", ("Smcpe", "x0"): "ArrayLike | None",
    "shaper": "Shaper", "model": "Preisach", "value": "SupportsInt | SupportsIndex",
}
# what a getter or method documented as returning `object` returns, beyond the fields (default: a float64 array)
_RETURN_TYPES = {"model": "Preisach", "taps": "tuple[NDArray[np.int64], NDArray[np.float64]]"}


def _field_types(owner: str) -> tuple[dict, dict]:
    """(argument types, return types) of the Config fields of ``flexctl._core.<owner>``, from its Config._cpp."""
    from flexctl import _core

    fields = getattr(getattr(getattr(_core, owner, None), "Config", None), "_cpp", {"fields": {}})["fields"]
    args, rets = {}, {}
    for name, f in fields.items():
        base = {"real": "float", "count": "int", "array": "ArrayLike",
                "choice": "Literal[" + ", ".join(f'"{c}"' for c in f["choices"]) + "]"}[f["kind"]]
        out = {"real": "float", "count": "int", "array": "NDArray[np.float64]", "choice": "str"}[f["kind"]]
        args[name] = base + (" | None" if f["none"] is not None and f["kind"] != "array" else "")
        rets[name] = out + (" | None" if f["none_back"] else "")
    return args, rets


_DOC_TYPES = {"object": None, "numpy.ndarray": "NDArray[np.float64]", "tuple": "tuple[Any, ...]",
              "flexctl.shaping.Shaper": "Shaper", "typing.SupportsInt | typing.SupportsIndex": "SupportsInt | SupportsIndex"}


def _split_args(text: str) -> list[str]:
    out, depth, cur = [], 0, ""
    for ch in text:
        depth += ch in "([{" and 1 or 0
        depth -= ch in ")]}" and 1 or 0
        if ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    return [a for a in out + [cur.strip()] if a]


def _doc_type(t: str, owner: str, name: str, table: dict, method: str = "") -> str:
    t = t.strip()
    if t in _DOC_TYPES and _DOC_TYPES[t] is not None:
        return _DOC_TYPES[t]
    if t == "object":
        if table is _ARG_TYPES and name == "config":
            return f"{owner}.Config"
        if method == "run" and table is _ARG_TYPES:  # batch runs take a record of samples
            return table.get(name, "ArrayLike") if name in ("steps", "n", "count") else "ArrayLike"
        own = _field_types(owner)[0 if table is _ARG_TYPES else 1]
        if (owner, name) in table:
            return table[(owner, name)]
        if name in own and method in ("__init__", ""):  # a Config field: as the constructors and properties take it
            return own[name]
        return table.get(name, "ArrayLike" if table is _ARG_TYPES else "NDArray[np.float64]")
    if t.startswith("flexctl._core."):
        return t[len("flexctl._core."):]
    return t


def _signatures(fn, name: str) -> list[tuple[str, str]]:
    """(argument text, return text) of each overload in a pybind11 docstring."""
    sigs = []
    for line in (fn.__doc__ or "").splitlines():
        s = re.sub(r"^\d+\.\s+", "", line.strip())
        m = re.fullmatch(rf"{re.escape(name)}\((.*)\)\s*->\s*(.+)", s)
        if m and m.group(1) != "*args, **kwargs":
            sigs.append((m.group(1), m.group(2)))
    return sigs


def _def(owner: str, name: str, args: str, ret: str, static: bool, overload: bool, ind: str) -> list[str]:
    params = []
    for i, a in enumerate(_split_args(args)):
        if a == "/":
            params.append("/")
            continue
        m = re.fullmatch(r"(\w+)(?:\s*:\s*([^=]+?))?(?:\s*=\s*(.+))?", a)
        pname, ptype, default = m.group(1), m.group(2) or "object", m.group(3)
        if i == 0 and not static and pname in ("self", "arg0"):
            params.append("self")
            continue
        p = f"{pname}: {_doc_type(ptype, owner, pname, _ARG_TYPES, name)}"
        params.append(p + (" = ..." if default is not None else ""))
    r = _doc_type(ret, owner, name, _RETURN_TYPES)
    head = [f"{ind}@overload"] if overload else []
    head += [f"{ind}@staticmethod"] if static else []
    return head + [f"{ind}def {name}({', '.join(params)}) -> {r}: ..."]


def _class_stub(cls: type, ind: str = "", outer: str | None = None) -> list[str]:
    """The stub of class ``cls``; ``outer``: the controller a nested Config belongs to (the tables' key)."""
    import inspect

    name = cls.__name__
    owner = outer or name
    meta = "" if type(cls) is type else "(metaclass=_PybindType)"
    lines = [f"{ind}class {name}{meta}:"]
    doc = (cls.__doc__ or "").strip()
    if doc:
        lines.append(f'{ind}    """{doc.splitlines()[0]}"""')
    body = []
    for key, raw in cls.__dict__.items():
        if key in ("__doc__", "__module__", "__dict__", "__weakref__", "_pybind11_conduit_v1_") or \
                key.startswith(f"_{name}__") or key == "__entries" or re.match(r"_[a-z]", key):  # private
            continue
        if isinstance(raw, type):
            body += _class_stub(raw, ind + "    ", owner)
        elif key == "__members__":  # a pybind11 enum's name -> member table
            body.append(f"{ind}    __members__: ClassVar[dict[str, {name}]]")
        elif isinstance(raw, cls):  # an enum member
            body.append(f"{ind}    {key}: ClassVar[{name}]")
        elif isinstance(raw, property):
            text = (raw.fget.__doc__ or "").strip().splitlines()
            m = re.search(r"\((.*)\)\s*->\s*(.+)", text[0]) if text else None
            rtype = _doc_type(m.group(2), owner, key, _RETURN_TYPES) if m else "Any"
            body += [f"{ind}    @property", f"{ind}    def {key}(self) -> {rtype}: ..."]
            if raw.fset is not None:
                vt = _doc_type("object", owner, key, _ARG_TYPES)
                body += [f"{ind}    @{key}.setter", f"{ind}    def {key}(self, value: {vt}) -> None: ..."]
        elif callable(raw) or isinstance(raw, staticmethod):
            static = isinstance(raw, staticmethod) or isinstance(inspect.getattr_static(cls, key), staticmethod)
            fn = getattr(cls, key)
            sigs = _signatures(fn, key)
            if not sigs:
                continue
            if key in ("__eq__", "__ne__"):  # object's signature (pybind11 overloads it per operand type)
                body.append(f"{ind}    def {key}(self, other: object, /) -> bool: ...")
                continue
            for args, ret in sigs:
                body += _def(owner, key, args, ret, static, len(sigs) > 1, ind + "    ")
    return lines + (body or [f"{ind}    ..."])


def core_stub() -> str:
    """The text of python/flexctl/_core.pyi, from the imported flexctl._core."""
    from flexctl import _core

    out = ['"""Type stub of flexctl._core (generated by `python -m flexctl._devtools stub`; do not edit)."""', "",
           "from typing import Any, ClassVar, Literal, SupportsIndex, SupportsInt, overload", "",
           "import numpy as np", "from numpy.typing import ArrayLike, NDArray", "", "from flexctl.shaping import Shaper",
           "", "", "class _PybindType(type):", '    """The metaclass of the bound classes (pybind11\'s)."""', ""]
    for key in sorted(vars(_core)):
        obj = getattr(_core, key)
        if isinstance(obj, type) and obj.__module__ == "flexctl._core":
            out += [""] + _class_stub(obj) + [""]
    # the registry of the Python layer (module.cpp, from FLEXCTL_CONTROLLERS): (stem, class) rows
    classes = " | ".join(f"type[{cls.__name__}]" for _, cls in _core.CONTROLLERS)
    out += ["", "#: (stem, class) of every controller, in the C++ registry's order (FLEXCTL_CONTROLLERS)",
            f"CONTROLLERS: tuple[tuple[str, {classes}], ...]"]
    return "\n".join(out).rstrip() + "\n"


STUB = Path(__file__).resolve().parent / "_core.pyi"


def main(argv: list[str] | None = None) -> int:
    """``python -m flexctl._devtools stub [--check]``: write (or compare) python/flexctl/_core.pyi."""
    args = sys.argv[1:] if argv is None else argv
    if not args or args[0] != "stub":
        print("usage: python -m flexctl._devtools stub [--check]", file=sys.stderr)
        return 2
    text = core_stub()
    if "--check" in args:
        same = STUB.is_file() and STUB.read_text() == text
        print("up to date" if same else f"{STUB} is out of date: python -m flexctl._devtools stub")
        return 0 if same else 1
    STUB.write_text(text)
    print(f"wrote {STUB}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
