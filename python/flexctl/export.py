"""Tune in Python, ship in C++: the C++ source of a controller's configuration, exact to the bit.

:func:`cpp` turns a configured controller of :mod:`flexctl._core` into a header that firmware includes
next to the flexctl headers::

    import flexctl
    from flexctl import export, shaping

    shaper = flexctl.ImpulseShaper(shaping.zvd(wn=6.0, zeta=0.02), dt=1e-3)
    open("axis_shaper.hpp", "w").write(export.cpp(shaper, "axis_shaper", scalar="float"))

.. code-block:: cpp

    #include "axis_shaper.hpp"
    static axis_shaper::Controller g_shaper;          // flexctl::ImpulseShaper<float, 3, 2099>
    int init() { return g_shaper.configure(axis_shaper::config()).ok() ? 0 : -1; }

Every number is written as a hexadecimal floating-point literal, so the C++ ``Config`` holds exactly the
doubles of the Python one (``scalar="double"``: the C++ controller then computes bit for bit what
``_core`` computes) or their nearest floats (``scalar="float"``). The header defines, in namespace
``name``: ``Scalar``, ``Controller`` (the core class with the compile-time sizes this configuration needs)
and ``config()`` (also ``constexpr kConfig`` when the Config is a literal type, i.e. holds no Eigen
matrix); an impulse shaper adds the FIR taps ``_core`` realised (``kTapCount``, ``kTapDelays``,
``kTapWeights``), a ``Cnia`` adds its Preisach model (``Model``, ``model_config()``). A ``CommandTable``
is exported with ``MaxRows`` = its rows ``T`` (and ``Width`` = its columns), a ``StateFeedback`` with the
``NX, NU, NY`` of its matrices.

Every class of the registry ``flexctl._core.CONTROLLERS`` is exported, with no list of its own here: the header
is ``flexctl/<stem>.hpp``; what only the binding knows (the C++ template arguments spelled from the configuration,
each field's kind, layout, enum type and ``None`` value, which Config attributes are template parameters, a model
exported alongside) the binding states as the classes' ``_cpp`` attributes (python/bindings/fields.hpp,
declare.hpp).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

__all__ = ["cpp", "literal"]

_SCALARS = {"double": np.float64, "float": np.float32}
_CPP_KEYWORDS = frozenset(
    "alignas alignof and and_eq asm auto bitand bitor bool break case catch char char16_t char32_t class compl "
    "const constexpr const_cast continue decltype default delete do double dynamic_cast else enum explicit "
    "export extern false float for friend goto if inline int long mutable namespace new noexcept not not_eq "
    "nullptr operator or or_eq private protected public register reinterpret_cast return short signed sizeof "
    "static static_assert static_cast struct switch template this thread_local throw true try typedef typeid "
    "typename union unsigned using virtual void volatile wchar_t while xor xor_eq flexctl std".split())

# The namespace ``name`` of an exported header stands at global scope after <limits>, <cmath>, <cstdint>, <array>
# and, for the Eigen controllers, <Eigen/Core>: it may be none of the names those headers define there, as a macro
# (NAN, INFINITY, EOF, M_PI; with -std=gnu++17 also linux and unix) or as a function, object or type (sin, errno,
# timezone, div_t); nor main, std or a keyword. The rules below (_name_problem) refuse them by kind; what no rule covers is
# listed: the C library's names (C17 7.x, reserved at global scope by C++17 [extern.names]) with the POSIX and
# GNU ones that glibc declares in those headers (g++ defines _GNU_SOURCE), taken from g++ 12 / glibc 2.36 by
# compiling ``namespace <identifier> {}`` after the headers for every identifier they contain (tests/test_export.py
# compiles a corpus the same way). Math functions also stand for their f/l/fN/fNx variants, the others for their
# _r, _unlocked and 64 variants. Other C libraries (newlib, musl) declare a subset of these plus a few of their own.
_CPP20_KEYWORDS = frozenset("char8_t concept consteval constinit co_await co_return co_yield requires".split())
_C_LIBRARY_NAMES = frozenset((
    "a64l abort abs acos acosh aligned_alloc alloca arc4random arc4random_buf arc4random_uniform asctime asin "
    "asinh asprintf at_quick_exit atan atan2 atanh atexit atof atoi atol basename bcmp bcopy bsearch btowc bzero "
    "calloc canonicalize canonicalize_file_name cbrt ceil clearenv clearerr clock clone copysign cos cosh ctermid "
    "ctime cuserid daddl daylight ddivl dfmal difftime div dmull dprintf drand48 drand48_data drem dsqrtl dsubl "
    "duplocale dysize ecvt erand48 erf erfc errno exit exp exp10 exp2 explicit_bzero expm1 fabs fadd fclose "
    "fcloseall fcvt fd_mask fd_set fdim fdiv fdopen feof ferror fflush ffma ffs fgetc fgetpos fgets fgetwc fgetws "
    "fileno finite flockfile floor fma fmax fmaximum fmaximum_mag fmaximum_mag_num fmaximum_num fmaxmag fmemopen "
    "fmin fminimum fminimum_mag fminimum_mag_num fminimum_num fminmag fmod fmul fopen fopencookie fpclassify "
    "fprintf fputc fputs fputwc fputws fread free freelocale freopen frexp fromfp fromfpx fscanf fseek fseeko "
    "fsetpos fsqrt fsub ftell ftello ftrylockfile funlockfile fwide fwprintf fwrite fwscanf gamma gcvt getc "
    "getchar getcpu getdate getdate_err getdelim getenv getline getloadavg getpayload getpt getsubopt getw getwc "
    "getwchar gmtime grantpt hypot i386 ilogb index initstate isalnum isalpha isascii isblank iscanonical iscntrl "
    "isctype isdigit iseqsig isfinite isgraph isgreater isinf isinff isinfl isless islower isnan isnanf isnanl "
    "isnormal isprint ispunct issignaling isspace isupper iswalnum iswalpha iswblank iswcntrl iswctype iswdigit "
    "iswgraph iswlower iswprint iswpunct iswspace iswupper iswxdigit isxdigit iszero itimerspec j0 j1 jmp_buf jn "
    "jrand48 l64a labs lcong48 lconv ldexp ldiv lgamma linux llabs lldiv llogb llrint llround localeconv "
    "localtime log log10 log1p log2 logb longjmp lrand48 lrint lround malloc math_errhandling mblen mbrlen "
    "mbrtowc mbsinit mbsnrtowcs mbsrtowcs mbstowcs mbtowc memccpy memchr memcmp memcpy memfrob memmem memmove "
    "mempcpy memrchr memset mips mkdtemp mkostemp mkostemps mkstemp mkstemps mktemp mktime modf mrand48 nan "
    "nanosleep nearbyint newlocale nextafter nextdown nexttoward nextup nrand48 obstack obstack_printf "
    "obstack_vprintf on_exit open_memstream open_wmemstream pclose perror popen pow printf "
    "program_invocation_name program_invocation_short_name pselect ptsname putc putchar putenv puts putw putwc "
    "putwchar qecvt qfcvt qgcvt qsort quick_exit raise rand random random_data rawmemchr realloc reallocarray "
    "realpath remainder remove remquo rename renameat renameat2 rewind rindex rint round roundeven rpmatch scalb "
    "scalbln scalbn scanf secure_getenv seed48 select setbuf setbuffer setenv setjmp setlinebuf setlocale setns "
    "setpayload setpayloadsig setstate setvbuf sigabbrev_np sigdescr_np sigevent signal signbit signgam "
    "significand sin sincos sinh snprintf sparc sprintf sqrt srand srand48 srandom sscanf stderr stdin stdout "
    "stpcpy stpncpy strcasecmp strcasestr strcat strchr strchrnul strcmp strcoll strcpy strcspn strdup strerror "
    "strerrordesc_np strerrorname_np strfromd strfromf strfromf128 strfromf32 strfromf32x strfromf64x strfroml "
    "strfry strftime strlen strncasecmp strncat strncmp strncpy strndup strnlen strpbrk strptime strrchr strsep "
    "strsignal strspn strstr strtod strtof strtof128 strtof32 strtof32x strtof64x strtok strtol strtold strtoq "
    "strtoul strtouq strverscmp strxfrm sun swprintf swscanf system tan tanh tempnam tgamma time timegm timelocal "
    "timespec timespec_get timespec_getres timeval timex timezone tm tmpfile tmpnam toascii tolower totalorder "
    "totalorderf128 totalorderf32 totalorderf32x totalorderf64x totalordermag totalordermagf128 totalordermagf32 "
    "totalordermagf32x totalordermagf64x toupper towctrans towlower towupper trunc tzname tzset u_char u_int "
    "u_long u_short ufromfp ufromfpx uint ulong ungetc ungetwc unix unlockpt unsetenv unshare uselocale ushort "
    "va_list valloc vasprintf vax vdprintf vfprintf vfscanf vfwprintf vfwscanf vprintf vscanf vsnprintf vsprintf "
    "vsscanf vswprintf vswscanf vwprintf vwscanf wcpcpy wcpncpy wcrtomb wcscasecmp wcscat wcschr wcschrnul wcscmp "
    "wcscoll wcscpy wcscspn wcsdup wcsftime wcslen wcsncasecmp wcsncat wcsncmp wcsncpy wcsnlen wcsnrtombs wcspbrk "
    "wcsrchr wcsrtombs wcsspn wcsstr wcstod wcstof wcstof128 wcstof32 wcstof32x wcstof64x wcstok wcstol wcstold "
    "wcstombs wcstoq wcstoul wcstouq wcswcs wcswidth wcsxfrm wctob wctomb wctrans wctrans_l wctype wctype_l "
    "wcwidth wmemchr wmemcmp wmemcpy wmemmove wmempcpy wmemset wprintf wscanf y0 y1 yn "
).split())
# The POSIX names (IEEE Std 1003.1-2017) glibc declares at global scope in the system headers an embedded project
# includes before the exported header: <unistd.h>, <fcntl.h>, <sys/types.h>, <sys/stat.h>, <sys/times.h>,
# <utime.h>, <csignal>, <pthread.h>, <time.h>, <cstdio>, <cstdlib>, <cstring> (read, write, kill, stat, environ,
# optarg, tms; the si_* and st_*time members are macros). Found the same way (g++ 12 / glibc 2.36, -std=c++17 and
# gnu++17); their 64 and _r variants are refused through _VARIANTS.
_POSIX_NAMES = frozenset((
    "access acct alarm brk chdir chmod chown chroot close close_range closefrom confstr copy_file_range creat crypt "
    "daemon dup dup2 dup3 eaccess endusershell environ euidaccess execl execle execlp execv execve execveat execvp "
    "execvpe f_owner_ex faccessat fallocate fchdir fchmod fchmodat fchown fchownat fcntl fdatasync fexecve "
    "file_handle flock fork fpathconf fstat fstatat fsync ftruncate futimens get_current_dir_name getcwd "
    "getdomainname getdtablesize getegid getentropy geteuid getgid getgroups gethostid gethostname getlogin getopt "
    "getpagesize getpass getpgid getpgrp getpid getppid getresgid getresuid getsid gettid getuid getumask "
    "getusershell getwd group_member gsignal iovec isatty kill killpg lchmod lchown link linkat lockf lseek lstat "
    "mkdir mkdirat mkfifo mkfifoat mknod mknodat name_to_handle_at nice open open_by_handle_at openat optarg opterr "
    "optind optopt pathconf pause pipe pipe2 pread profil psiginfo psignal pwrite read readahead readlink "
    "readlinkat revoke rmdir sa_handler sa_sigaction sbrk setdomainname setegid seteuid setgid sethostid "
    "sethostname setlogin setpgid setpgrp setregid setresgid setresuid setreuid setsid setuid setusershell si_addr "
    "si_addr_lsb si_arch si_band si_call_addr si_fd si_int si_lower si_overrun si_pid si_pkey si_ptr si_status "
    "si_stime si_syscall si_timerid si_uid si_upper si_utime si_value sigaction sigaddset sigaltstack sigandset "
    "sigblock sigcontext sigdelset sigemptyset sigev_notify_attributes sigev_notify_function sigfillset siggetmask "
    "sighold sigignore siginterrupt sigisemptyset sigismember sigorset sigpause sigpending sigprocmask sigqueue "
    "sigrelse sigreturn sigset sigsetmask sigstack sigsuspend sigtimedwait sigval sigwait sigwaitinfo sleep splice "
    "ssignal st_atime st_ctime st_mtime stat statx statx_timestamp swab symlink symlinkat sync sync_file_range "
    "syncfs syscall sysconf sysv_signal tcgetpgrp tcsetpgrp tee tgkill times tms truncate ttyname ttyslot ualarm "
    "umask unlink unlinkat usleep utimbuf utime utimensat vfork vhangup vmsplice write "
).split())
# The C17 7.3 <complex.h> functions (7.3.5-7.3.9: cabs, carg, cimag, conj, cproj, creal and the complex cacos ...
# ctanh, cexp, clog, cpow, csqrt), with their f/l variants through _VARIANTS: no header an exported one is used
# after declares them, but g++ knows them as built-in functions (GCC manual, "Other Built-in Functions Provided by
# GCC": the ISO C99 functions), so ``namespace cabs {}`` draws -Wbuiltin-declaration-mismatch, a warning on by
# default and an error under -Werror. The 66 names (22 here, times "", f, l) are those g++ 12 reports so for
# ``namespace <name> {}`` after the headers below, tried for every 7.3 function name.
_COMPLEX_NAMES = frozenset((
    "cabs cacos cacosh carg casin casinh catan catanh ccos ccosh cexp cimag clog conj cpow cproj creal csin csinh "
    "csqrt ctan ctanh").split())
_RESERVED_PREFIX = re.compile(r"(?:pthread|sched|clock|timer|posix|atomic|cnd|mtx|thrd|tss)_")  # C17 <threads.h>
#                                            <stdatomic.h> and POSIX <pthread.h> <sched.h> <time.h> families
_VARIANTS = ("_unlocked", "_r", "_l", "64", "f32x", "f64x", "f128", "f16", "f32", "f64", "f", "l")
_NARROWING = re.compile(r"f(?:32|64|128)x?(?:add|sub|mul|div|fma|sqrt)f(?:32|64|128)x?")  # C23 7.12.14 (glibc)


def _c_library(name: str, depth: int) -> bool:
    """``name`` is in _C_LIBRARY_NAMES, _POSIX_NAMES or _COMPLEX_NAMES, or is one of them with up to ``depth``
    variant suffixes (lgammaf128_r, cabsf)."""
    return name in _C_LIBRARY_NAMES or name in _POSIX_NAMES or name in _COMPLEX_NAMES or depth > 0 and any(
        name.endswith(v) and len(name) > len(v) and _c_library(name[: -len(v)], depth - 1) for v in _VARIANTS)


def _name_problem(name) -> str | None:
    """Why ``name`` cannot be the namespace of an exported header, or None."""
    if not isinstance(name, str) or not name.isascii() or not name.isidentifier():
        return "expected a C++ identifier (ASCII letters, digits and _, not starting with a digit)"
    if name in _CPP_KEYWORDS or name in _CPP20_KEYWORDS:
        return "a C++ keyword (or a namespace the header uses)"
    if name.startswith("_") or "__" in name:
        return "reserved to the implementation (a leading _ or a double __, C++17 [lex.name])"
    if name in ("main", "posix", "Eigen") or re.fullmatch(r"std\d*", name):
        return "reserved (main, std, stdN, posix: C++17 [basic.start.main], [namespace.future]) or Eigen's namespace"
    if not re.search(r"[a-z]", name) or re.match(r"[A-Z][A-Z0-9]*_", name):
        return "the form of a macro (no lower-case letter, or an upper-case prefix and _: NAN, M_PIl, FLEXCTL_X)"
    if name.endswith("_t"):
        return "a type name of the C library's form (POSIX reserves every name ending in _t)"
    if _RESERVED_PREFIX.match(name) or _NARROWING.fullmatch(name) or _c_library(name, 3):
        return ("declared at global scope by the C library (or reserved for it) where the header is used, or a "
                "built-in function of g++ (the <complex.h> ones: cabs, conj)")
    return None


def literal(value: float, scalar: str = "double", what: str = "value") -> str:
    """The C++ literal of ``value`` as ``scalar``: a hex float holding exactly the (rounded) value.

    Parameters
    ----------
    value : float
        A float64 value.
    scalar : {"double", "float"}
        The C++ type; ``"float"`` rounds to the nearest float (as ``Scalar(value)`` does in C++).
    what : str
        Name used in the error message.

    Returns
    -------
    str
        E.g. ``"0x1.0624dd2f1a9fcp-10"`` (double) or ``"0x1.0624dep-10f"`` (float); infinities and the
        largest finite doubles (the cores' "no limit" defaults) as ``std::numeric_limits<Scalar>`` terms.

    Raises
    ------
    ValueError
        ``value`` is NaN, or finite and outside the range of ``scalar``.
    """
    v = float(value)
    lim = "std::numeric_limits<Scalar>::"
    if math.isnan(v):
        raise ValueError(f"{what}: NaN has no place in a configuration")
    if math.isinf(v):
        return f"{lim}infinity()" if v > 0 else f"-{lim}infinity()"
    if abs(v) == np.finfo(np.float64).max:  # the double "no limit": the Scalar's own
        return f"{lim}max()" if v > 0 else f"{lim}lowest()"
    if scalar == "double":
        return _hex(v, "")
    with np.errstate(over="ignore"):
        f = np.float32(v)
    if math.isinf(f):
        raise ValueError(f"{what}: {v!r} is outside the range of float")
    return _hex(float(f), "f")


def _hex(v: float, suffix: str) -> str:
    h = v.hex()  # [-]0x1.<13 hex digits>p<exp>
    m = re.fullmatch(r"(-?0x[01])\.([0-9a-f]+)p([+-]\d+)", h)
    if m is None:  # pragma: no cover - float.hex always matches
        return h + suffix
    frac = m.group(2).rstrip("0") or "0"
    return f"{m.group(1)}.{frac}p{m.group(3)}{suffix}"


# -- what the binding says of each class ---------------------------------------------------------------------------
# The registry (flexctl._core.CONTROLLERS) gives each class its stem, hence its header flexctl/<stem>.hpp; the
# binding gives the rest (python/bindings/fields.hpp and declare.hpp): Config._cpp, each field's kind, C++ layout,
# enum type and None value, and whether the Config is a literal type; the class's _cpp, its template arguments as a
# str.format of its attributes, the Config's derived attributes that are template arguments, and a model attribute.


@dataclass(frozen=True)
class _Form:
    """How one bound controller class becomes C++ (read from the binding by :func:`_form`)."""

    cls: type
    header: str
    sizes: str
    fields: dict
    literal_config: bool
    template_fields: frozenset
    model: str | None

    def cpp_type(self, controller) -> str:
        args = self.sizes.format_map(_Attributes(controller))
        return f"flexctl::{self.cls.__name__}<Scalar{', ' + args if args else ''}>"


class _Attributes(dict):
    """str.format_map's view of a controller: ``{M}``, ``{config.rows}``, ``{config.everett.shape[0]}``."""

    def __init__(self, controller):
        super().__init__()
        self.controller = controller

    def __missing__(self, key):
        return getattr(self.controller, key)


def _forms() -> dict[type, _Form]:
    """Every registry class's :class:`_Form`, by class object (made once)."""
    global _FORMS
    if _FORMS is None:
        from flexctl import _core

        forms = {}
        for stem, cls in _core.CONTROLLERS:
            own = getattr(cls, "_cpp", {})
            conf = cls.Config._cpp
            template = {n for n, f in conf["fields"].items() if f["own"]} | set(own.get("derived", ()))
            forms[cls] = _Form(cls, f"flexctl/{stem}.hpp", own.get("sizes", ""), conf["fields"], conf["literal"],
                               frozenset(template), own.get("model"))
        _FORMS = forms
    return _FORMS


_FORMS: dict[type, _Form] | None = None


def _taps(s, scalar):
    """The FIR taps of a controller that realises them (a ``taps`` property: the impulse shaper)."""
    delays, weights = s.taps
    d = ", ".join(str(int(x)) for x in delays)
    w = ",\n    ".join(literal(x, scalar, "taps") for x in weights)
    note = ("" if scalar == "double" else
            "// (the float core realises them in float arithmetic: equal to these within a few ulp)\n")
    return (f"// The FIR taps _core realised from this Config (tap_delay(j), tap_weight(j) after configure()).\n{note}"
            f"constexpr int kTapCount = {len(delays)};\n"
            f"constexpr int kTapDelays[kTapCount] = {{{d}}};\n"
            f"constexpr Scalar kTapWeights[kTapCount] = {{\n    {w}}};\n"
            f"constexpr int kDelaySamples = {int(s.delay_samples)};\n")


def _nonzero(a) -> list[tuple]:
    """(index, value) of the entries Config{} does not already hold: +0.0 need not be written (-0.0 is, to keep
    the bits)."""
    return [(k, float(v)) for k, v in np.ndenumerate(a) if v != 0.0 or math.copysign(1.0, v) < 0]


def _square(name, table, count):
    # the layout "square:<count>": C++ stores E(u_i, u_j) at [i * MaxGrid + j]; the exported MaxGrid is the size G
    t = np.asarray(table, dtype=np.float64)
    g = t.shape[0]
    return [(count, int(g))] + [(f"{name}[{i * g + j}]", v) for (i, j), v in _nonzero(t)]


def _rows(name, table, rows):
    # the layout "rows": C++ stores row i at name[i] (std::array rows of Width); MaxRows is exported as the rows T
    a = np.asarray(table, dtype=np.float64).reshape(int(rows), -1)
    return [(f"{name}[{i}][{j}]", v) for (i, j), v in _nonzero(a)]


# -- emission ------------------------------------------------------------------------------------------------------


def _fields(config) -> list[str]:
    """The Config's public data attributes, in the order its repr lists them (the core's kFields)."""
    text = repr(config)
    names = [a for a in dir(config) if not a.startswith("_") and not callable(getattr(config, a))]

    def pos(a):
        for lead in ("(", ", "):
            i = text.find(f"{lead}{a}=")
            if i >= 0:
                return i
        return len(text)
    return sorted(names, key=lambda a: (pos(a), a))


def _assignments(form: _Form, controller, scalar: str) -> list[str]:
    cfg = controller.config
    lines = []
    for name in _fields(cfg):
        if name in form.template_fields:
            continue
        value = getattr(cfg, name)
        spec = form.fields.get(name, {})
        layout = spec.get("layout", "")
        if layout.startswith("square:"):
            pairs = _square(name, value, layout.partition(":")[2])
        elif layout == "rows":
            pairs = _rows(name, value, np.shape(value)[0])
        elif value is None:
            if spec.get("none") is None:
                raise ValueError(f"{name}: None has no C++ value in {type(controller).__name__}")
            pairs = [(name, int(spec["none"]) if spec["kind"] == "count" else spec["none"])]
        elif isinstance(value, str):
            if spec.get("enum") is None:
                raise ValueError(f"{name}: no C++ enumerator for {value!r}")
            pairs = [(name, _Raw(f"{spec['enum']}::{value.capitalize()}"))]
        elif isinstance(value, np.ndarray):
            a = np.asarray(value, dtype=np.float64)
            if a.ndim == 1:
                pairs = [(f"{name}[{i}]", float(x)) for i, x in enumerate(a)]
            elif a.ndim == 2:
                pairs = [(f"{name}({i}, {j})", float(a[i, j])) for i in range(a.shape[0]) for j in range(a.shape[1])]
            else:
                raise ValueError(f"{name}: arrays of {a.ndim} dimensions have no C++ mapping")
        else:
            pairs = [(name, value)]
        for member, v in pairs:
            if isinstance(v, _Raw):
                rhs = str(v)
            elif isinstance(v, (bool, np.bool_)):
                rhs = "true" if v else "false"
            elif isinstance(v, (int, np.integer)):
                rhs = str(int(v))
            else:
                rhs = literal(v, scalar, name)
            lines.append(f"  c.{member} = {rhs};")
    return lines


class _Raw(str):
    """A C++ expression written as is (an enumerator)."""


def _part(form: _Form, controller, scalar: str, alias: str, fn: str) -> str:
    body = "\n".join(_assignments(form, controller, scalar))
    spec = "constexpr" if form.literal_config else "inline"
    out = (f"using {alias} = {form.cpp_type(controller)};\n\n"
           f"/// The tuned {type(controller).__name__} Config (configure a static {alias} from it once).\n"
           f"{spec} {alias}::Config {fn}() noexcept {{\n"
           f"  {alias}::Config c{{}};\n{body}\n  return c;\n}}\n")
    if form.literal_config:
        const = "kConfig" if fn == "config" else "k" + "".join(w.title() for w in fn.split("_"))
        out += f"/// The same Config as a constant (it can live in flash).\ninline constexpr {alias}::Config {const} = {fn}();\n"
    if hasattr(controller, "taps"):
        out += "\n" + _taps(controller, scalar)
    return out


def _form(obj) -> _Form | None:
    """The :class:`_Form` of ``obj``'s class when it is exactly a registry class of ``flexctl._core`` (looked up by
    the class object, not its name), else None."""
    return _forms().get(type(obj))


def _described(obj) -> str:
    """``obj``'s class for a message, with the ``flexctl._core`` class it derives from, if any."""
    t = type(obj)
    base = next((b for b in t.__mro__[1:] if b in _forms()), None)
    text = f"{t.__module__}.{t.__qualname__}"
    if base is None:
        return text
    return f"{text}, a subclass of flexctl._core.{base.__name__} (its Python overrides have no C++ form)"


def cpp(controller, name: str, scalar: str = "double") -> str:
    """C++ header source holding ``controller``'s configuration exactly, in namespace ``name``.

    Parameters
    ----------
    controller : flexctl._core controller
        A configured instance of one of the classes of ``flexctl._core.CONTROLLERS`` (``ImpulseShaper``, ``Smcpe``,
        ``TimeOptimalTrajectory``, ``MirrorDescentIsm``, ``RepetitiveLearningSmc``, ``Preisach``, ``Cnia``,
        ``StateFeedback``, ``CommandTable``), of that exact class: a Python subclass is refused (its overrides
        have no C++ form), and so is a ``Cnia`` whose model is a subclass of ``Preisach``.
    name : str
        A C++ identifier: the namespace of the definitions (and, by convention, the header's file name). A name
        that is accepted compiles (g++ with glibc, -std=c++17 and -std=gnu++17) when the header is included after
        any of <limits>, <cmath>, <cstdint>, <array>, <Eigen/Core>, <cstdio>, <cstdlib>, <cstring>, <csignal>,
        <time.h>, <pthread.h>, <unistd.h>, <fcntl.h>, <sys/types.h>, <sys/stat.h>, <sys/times.h> and
        <utime.h>; names the C library or POSIX declare at global scope there (``sin``, ``read``, ``stat``,
        ``environ``, ``tms``), their macros (``NAN``, ``si_pid``), the <complex.h> functions g++ knows as
        built-ins (``cabs``, ``conj``, ``csqrtf``: a warning, an error under -Werror), keywords and reserved
        names are refused. Other headers or C libraries may declare more names.
    scalar : {"double", "float"}
        The Scalar of the C++ controller. With ``"double"`` the C++ Config is bit for bit the Python one;
        with ``"float"`` each number is its nearest float.

    Returns
    -------
    str
        Self-contained header source (``#pragma once``, includes the flexctl header it needs).

    Raises
    ------
    TypeError
        ``controller`` is not an exportable controller (or its model is not), the message starting
        ``controller:``.
    ValueError
        ``name`` is not a C++ identifier, ``scalar`` is not ``"double"``/``"float"``, or a value does not fit
        the Scalar (the message starts with the field name).
    """
    if scalar not in _SCALARS:
        raise ValueError(f"scalar: expected 'double' or 'float', got {scalar!r}")
    problem = _name_problem(name)
    if problem is not None:
        raise ValueError(f"name: {name!r} cannot name the header's namespace: {problem}")
    form = _form(controller)
    if form is None:
        names = ", ".join(c.__name__ for c in _forms())
        raise TypeError(f"controller: expected one of flexctl._core.{names} (the class itself), got "
                        f"{_described(controller)}")
    if hasattr(controller, "configured") and not controller.configured:
        raise ValueError("controller: not configured")
    parts = []
    headers = [form.header]
    if form.model is not None:
        model = getattr(controller, form.model)
        mform = _form(model)
        if mform is None:
            raise TypeError(f"controller: its {form.model} must be a flexctl._core class itself, got "
                            f"{_described(model)}")
        headers.insert(0, mform.header)
        parts.append(_part(mform, model, scalar, "Model", "model_config"))
    parts.append(_part(form, controller, scalar, "Controller", "config"))
    from flexctl import __version__

    includes = "".join(f'#include "{h}"\n' for h in headers)
    return (f"// {name}: a {form.cls.__name__} configuration exported by flexctl {__version__} (flexctl.export.cpp, "
            f"scalar={scalar}).\n"
            "// Every number is a hex float: exactly the value tuned in Python"
            + (" (rounded to the nearest float).\n" if scalar == "float" else ".\n")
            + "#pragma once\n\n#include <limits>\n\n" + includes
            + f"\nnamespace {name} {{\n\nusing Scalar = {scalar};\n" + "\n".join(parts) + f"\n}}  // namespace {name}\n")
