"""Build the instrument as LV2, VST3 and CLAP plugins: the compiled block as a native object.

``singingbowl plugin build`` (:func:`build`):

1. compiles the plugin's entry points (:mod:`singingbowl.synth.plugin.dsp`: the
   block, the voices side by side, the kernel and the MIDI map, the code that
   ``play`` runs), takes their LLVM IR, keeps the four entries and what they
   reach (every other symbol internal, the rest dropped), and emits one object
   for this machine's CPU with llvmlite (:func:`dsp_object`);
2. checks the object's undefined symbols: libm's and ``memcpy``/``memset``/``memmove``
   only (no allocator, no thread, no Python or Numba runtime);
3. writes ``singingbowl_dsp.h`` (the array sizes and order from
   :data:`singingbowl.synth.arrays.BLOCK_ARRAYS`, the parameters, the entry points) and
   ``singingbowl_data.cpp`` (the instrument at rest and the MIDI bank's presets, baked
   at :data:`BAKED_RATE` by the Python code that prepares them for ``play``, with the
   modal data from which ``sb_rate`` computes them at the host's rate, by the same
   compiled functions);
4. builds the C++ shell (``shell/SingingBowlPlugin.cpp``) with Debian's DPF and
   g++, and the LV2 bundle's TTL with DPF's generator.

Numba's compiled code references the runtime's refcount release
(``NRT_MemInfo_call_dtor``) wherever it takes an array view; every array here
is a view of memory the shell owns (no meminfo), and the object has no
allocation symbol (checked), so that call can never be reached: it is defined
as an empty function inside the object.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np

#: the sample rate the instrument is baked at, Hz; the plugin computes its rows for the host's rate from
#: what is baked with them (:func:`singingbowl.synth.plugin.dsp.at_rate`), any rate of ``RATE_RANGE``
BAKED_RATE = 48000.0
DEFAULT_VOICES = 16
MAX_BLOCK = 1024  # frames per call of the block; the shell splits longer host blocks
DPF_PATH = Path(os.environ.get("DPF_PATH", "/usr/share/dpf"))
SHELL = Path(__file__).resolve().parent / "shell"
#: the shell's files copied into the build (the window's two are compiled only with ``ui``)
SHELL_FILES = ("DistrhoPluginInfo.h", "SingingBowlPlugin.cpp", "SingingBowlView.hpp", "SingingBowlUI.cpp", "Makefile")
#: symbols the DSP object may need from outside: libm, and libc's memory copies
ALLOWED_SYMBOLS = frozenset({
    "memcpy", "memmove", "memset", "sin", "cos", "tan", "exp", "expm1", "log", "log1p", "log10", "log2", "pow",
    "sqrt", "floor", "ceil", "round", "trunc", "fmod", "atan", "atan2", "asin", "acos", "sinh", "cosh", "tanh",
    "hypot", "sincos", "exp2", "fma", "fmin", "fmax", "cbrt", "sinf", "cosf", "expf", "logf", "powf",
})


#: what the object may need on Windows besides: MinGW's stack probe (libgcc's ___chkstk_ms, which LLVM calls
#: for a frame larger than a page: it touches the frame's pages, nothing else)
WINDOWS_SYMBOLS = frozenset({"___chkstk_ms"})
#: MinGW-w64's compilers (Debian: g++-mingw-w64-x86-64), their POSIX-threads variant (DPF's mutexes)
MINGW_CC, MINGW_CXX = "x86_64-w64-mingw32-gcc-posix", "x86_64-w64-mingw32-g++-posix"


class PluginBuildError(RuntimeError):
    """The plugin cannot be built here; the message says what to install or what went wrong."""


#: the CPU levels the DSP object can be emitted for (``plugin build --cpu``; GCC's and LLVM's names): what each
#: needs of the CPU, and which CPUs have it
CPU_LEVELS = {
    "x86-64-v2": "SSE3, SSSE3, SSE4.1, SSE4.2 and POPCNT: every x86-64 CPU since about 2009 (Intel Nehalem, "
                 "AMD Bulldozer) and the x86-64 emulators of other machines",
    "x86-64-v3": "x86-64-v2 and AVX, AVX2, FMA, BMI1, BMI2, F16C, MOVBE: Intel Haswell (2013) and AMD "
                 "Excavator (2015) on; not some Pentium, Celeron and Atom CPUs sold since",
    "native": "this machine's CPU and every feature it has (what play compiles for): fastest here, and it may "
              "stop on an illegal instruction on another machine",
}
#: the level a build is for unless ``--cpu`` says otherwise (docs/plugin.md, "CPU level"; measured in
#: docs/reports/bench_cpu.md: x86-64-v3 is as fast as native and sounds as native bit for bit on this machine,
#: x86-64-v2 takes 1.7 to 2.1 times its CPU time; a CPU without AVX2 gets a silent plugin that says why, not a
#: crash)
DEFAULT_CPU = "x86-64-v3"
#: CPU features a native build is checked for at load (those GCC's __builtin_cpu_supports knows)
CHECKED_FEATURES = ("cmov", "mmx", "popcnt", "sse", "sse2", "sse3", "ssse3", "sse4.1", "sse4.2", "avx", "avx2",
                    "fma", "bmi", "bmi2", "f16c", "movbe", "sse4a", "fma4", "xop", "avx512f", "avx512vl", "avx512bw",
                    "avx512dq", "avx512cd")


def _host_cpu():
    import llvmlite.binding as llvm
    from numba.core import config

    llvm.initialize_native_target()
    llvm.initialize_native_asmprinter()
    cpu = config.CPU_NAME or llvm.get_host_cpu_name()
    features = config.CPU_FEATURES or llvm.get_host_cpu_features().flatten()
    return cpu, features


#: the systems the DSP object can be emitted for (``plugin build --target``): LLVM's target triple
TARGETS = {"linux": None, "windows": "x86_64-pc-windows-gnu"}


def _target_machine(level=DEFAULT_CPU, system="linux"):
    import llvmlite.binding as llvm

    if level not in CPU_LEVELS:
        raise PluginBuildError(f"--cpu {level!r}: the CPU level is one of {', '.join(CPU_LEVELS)}")
    if system not in TARGETS:
        raise PluginBuildError(f"--target {system!r}: the target is one of {', '.join(TARGETS)}")
    cpu, features = _host_cpu()
    if level != "native":
        # a level's own features only (LLVM's x86-64-v2 / -v3 processors); the IR Numba optimised for this
        # machine's vectors is legalised for them (a 4-wide vector becomes two SSE halves)
        cpu, features = level, ""
    if TARGETS[system] is None:
        target = llvm.Target.from_default_triple()
        # position-independent, for a shared library
        return target.create_target_machine(cpu=cpu, features=features, opt=3, reloc="pic", codemodel="default")
    # Windows x86-64 (MinGW-w64's COFF): the same IR, its functions in the C calling convention, which the
    # backend lowers to the Windows x64 one; the data layout differs only in symbol mangling
    target = llvm.Target.from_triple(TARGETS[system])
    return target.create_target_machine(cpu=cpu, features=features, opt=3, reloc="default", codemodel="default")


def cpu_requirements(level=DEFAULT_CPU) -> list:
    """What a DSP object of ``level`` needs of the CPU, in the names of GCC's ``__builtin_cpu_supports``
    (a level's own name where GCC knows it, else each feature a native build was emitted with)."""
    if level != "native":
        return [level]
    _, features = _host_cpu()
    have = {f[1:] for f in features.split(",") if f.startswith("+")}
    return [f for f in CHECKED_FEATURES if f in have]


def cpu_check_code(level=DEFAULT_CPU) -> str:
    """C for the generated header: ``SB_CPU_LEVEL`` and ``sb_cpu_missing()``, which returns the first
    requirement of the object this CPU lacks (NULL: none), for the shell to refuse to run on."""
    checks = "\n".join(f'    if (!__builtin_cpu_supports("{name}")) return "{name}";' for name in cpu_requirements(level))
    return (f'#define SB_CPU_LEVEL "{level}"\n'
            "/* the first CPU feature the DSP object needs that this CPU lacks (NULL: none); the shell runs none of\n"
            "   the compiled code where one is missing */\n"
            "static inline const char* sb_cpu_missing(void)\n{\n    __builtin_cpu_init();\n"
            f"{checks}\n    return 0;\n}}")


_DTOR = re.compile(r"^declare [^\n]*@NRT_MemInfo_call_dtor\(ptr[^)]*\)[^\n]*$", re.M)


#: the objects emitted in this process, by (CPU level, system): the IR and what LLVM makes of it depend on
#: nothing else, and emitting one takes half a minute (a test session asks for the same one several times)
_EMITTED: dict = {}


def dsp_object(path, cpu=DEFAULT_CPU, system="linux") -> list:
    """Emit the plugin's DSP object for the CPU level ``cpu`` (:data:`CPU_LEVELS`) to ``path``; returns its
    undefined symbols.

    Raises :class:`PluginBuildError` when a symbol outside :data:`ALLOWED_SYMBOLS` is
    needed (the compiled code would then allocate, lock or call Python)."""
    import llvmlite.binding as llvm

    from .dsp import ENTRIES

    tm = _target_machine(cpu, system)
    key = (cpu, system)
    if key in _EMITTED:
        Path(path).write_bytes(_EMITTED[key])
        return _checked_symbols(path, system)
    linked = None
    for name, entry in ENTRIES.items():
        ir = entry.inspect_llvm()
        ir = _DTOR.sub("define internal void @NRT_MemInfo_call_dtor(ptr %mi) {\n  ret void\n}", ir)
        module = llvm.parse_assembly(ir)
        if TARGETS[system] is not None:
            module.triple = tm.triple
            module.data_layout = str(tm.target_data)
        inner = entry.native_name[len("cfunc."):]
        for fn in module.functions:
            if fn.is_declaration:
                continue
            if fn.name == inner:
                fn.name = f"{name}_numba"
                fn.linkage = "external"
            else:
                fn.linkage = "internal"
        for g in module.global_variables:
            if not g.is_declaration:
                g.linkage = "internal"
        if linked is None:
            linked = module
        else:
            linked.link_in(module)  # internal names that clash are renamed
    pb = llvm.create_pass_builder(tm, llvm.create_pipeline_tuning_options(speed_level=0))
    mpm = llvm.create_new_module_pass_manager()
    mpm.add_global_dead_code_eliminate_pass()
    mpm.add_strip_dead_prototype_pass()
    mpm.run(linked, pb)
    linked.verify()
    _EMITTED[key] = tm.emit_object(linked)
    Path(path).write_bytes(_EMITTED[key])
    return _checked_symbols(path, system)


def _checked_symbols(path, system) -> list:
    """The object's undefined symbols, checked against what a plugin's audio thread may call."""
    undefined = undefined_symbols(path)
    bad = sorted(set(undefined) - ALLOWED_SYMBOLS - (WINDOWS_SYMBOLS if system == "windows" else frozenset()))
    if bad:
        raise PluginBuildError(f"the compiled block needs symbols a plugin's audio thread must not call: "
                               f"{', '.join(bad)}")
    return undefined


#: the DLLs a Windows build may import: Windows' own and its C runtime (nothing MinGW ships)
WINDOWS_DLLS = frozenset({"kernel32.dll", "msvcrt.dll", "user32.dll", "gdi32.dll", "opengl32.dll", "comdlg32.dll",
                          "ole32.dll", "shell32.dll", "advapi32.dll", "winmm.dll", "dwmapi.dll", "shlwapi.dll",
                          "uuid.dll", "comctl32.dll", "imm32.dll", "version.dll"})
#: what each Windows binary exports: the format's entry and nothing else
WINDOWS_EXPORTS = {"vst3": {"GetPluginFactory", "InitDll", "ExitDll", "DllMain"}, "clap": {"clap_entry", "DllMain"}}


def pe_imports_exports(path) -> tuple:
    """The DLLs a PE binary imports and the symbols it exports (MinGW's objdump)."""
    text = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(path)], capture_output=True, text=True,
                          check=True).stdout
    imports = sorted({m.lower() for m in re.findall(r"DLL Name: (\S+)", text)})
    exports, table = [], False
    for line in text.splitlines():
        if line.startswith("[Ordinal/Name Pointer] Table"):
            table = True
            continue
        if table:
            m = re.match(r"\s+\[\s*\d+\] (\S+)", line)
            if not m:
                break
            exports.append(m.group(1))
    return imports, sorted(exports)


def windows_binary(built: dict, kind: str) -> Path:
    """The DLL of a Windows build's ``kind`` (the VST3's inside its bundle)."""
    path = built[kind]
    return path / "Contents" / "x86_64-win" / "singingbowl.vst3" if kind == "vst3" else path


def check_windows_binaries(built: dict) -> None:
    """Each Windows DLL imports only Windows' own libraries, exports only its format's entry and carries no
    Python or Numba symbol; :class:`PluginBuildError` otherwise."""
    for kind in built:
        dll = windows_binary(built, kind)
        imports, exports = pe_imports_exports(dll)
        foreign = sorted(set(imports) - WINDOWS_DLLS)
        if foreign:
            raise PluginBuildError(f"the Windows {kind} imports {', '.join(foreign)}: only Windows' own libraries may be")
        entry = "clap_entry" if kind == "clap" else "GetPluginFactory"
        if entry not in exports or not set(exports) <= WINDOWS_EXPORTS[kind]:
            raise PluginBuildError(f"the Windows {kind} exports {', '.join(exports) or 'nothing'}: its entry "
                                   f"({', '.join(sorted(WINDOWS_EXPORTS[kind]))}) and only it must be")
        data = dll.read_bytes()
        for word in (b"PyObject", b"Py_Initialize", b"NRT_Allocate", b"numba_"):
            if word in data:
                raise PluginBuildError(f"the Windows {kind} carries {word.decode()}")


def undefined_symbols(path) -> list:
    """Undefined symbols of an object or shared library (``nm``), without version suffixes."""
    nm = shutil.which("nm")
    if nm is None:
        raise PluginBuildError("nm is missing: install binutils (Debian: apt-get install binutils)")
    flags = ["-D"] if str(path).endswith(".so") or ".so." in str(path) else []
    text = subprocess.run([nm, *flags, "--undefined-only", str(path)], check=True, capture_output=True,
                          text=True).stdout
    return sorted({line.split()[-1].split("@")[0] for line in text.splitlines() if line.strip()})


# -- baked data -------------------------------------------------------------------------------------------

def _c_number(x, integer):
    if integer:
        return str(int(x))
    x = float(x)
    if math.isnan(x):
        return "__builtin_nan(\"\")"
    if math.isinf(x):
        return "__builtin_inf()" if x > 0 else "-__builtin_inf()"
    return x.hex()


def _c_text(text) -> str:
    """A C string literal of ``text`` (UTF-8; quotes, backslashes and controls escaped)."""
    out = []
    for byte in str(text).encode("utf-8"):
        ch = chr(byte)
        out.append("\\" + ch if ch in '"\\' else ch if 32 <= byte < 127 else f"\\{byte:03o}")
    return '"' + "".join(out) + '"'


def _c_array(name, array):
    integer = np.issubdtype(array.dtype, np.integer)
    ctype = "int64_t" if integer else "double"
    flat = np.ascontiguousarray(array).ravel()
    body = ",".join(_c_number(x, integer) for x in flat)
    return f"static const {ctype} {name}[{max(1, flat.size)}] = {{{body}}};\n"


def instrument_at(rate, voices, mapping=None):
    """The instrument as ``play`` prepares it at ``rate`` (Hz) and its MIDI map: ``(block arrays, map
    arrays, bank)`` in the orders of the two tables (:data:`singingbowl.synth.arrays.BLOCK_ARRAYS`,
    :data:`singingbowl.synth.plugin.dsp.MAP_ARRAYS`), the map's tables ending with the voices' bowl
    at rest (what :func:`singingbowl.synth.plugin.dsp.at_rate` fills them from at another rate); and the
    :class:`singingbowl.synth.midi.MidiBank` (the names of its bowls and pujas)."""
    from singingbowl.engine import kernel_params
    from singingbowl.layout import P_HAND_GAP

    from ..midi import MidiMapper
    from ..pool import HAND_GAP_M
    from ..room import new_room
    from .dsp import RATE_RANGE
    from ..processor import Processor

    proc = Processor(voices=voices)
    proc.prepare(rate, MAX_BLOCK)
    pool = proc.pool
    mapper = MidiMapper(proc, mapping)
    desc, audible, modal, orders, pairs = mapper.rows
    bowl, puja = pool.presets[0]  # the voices' bowl at rest
    n, m = pool.n_modes, bowl.n_modes
    one_modal = np.zeros((1, 2, 3, n))
    one_modal[0, 0, :, :m] = bowl.frequency_a_hz, bowl.damping_a, bowl.mass_a_kg
    one_modal[0, 1, :, :m] = bowl.frequency_b_hz, bowl.damping_b, bowl.mass_b_kg
    one_orders = pool.arrays.orders[:1].copy()
    params = kernel_params(bowl, puja, 1.0 / (pool.sample_rate * pool.substeps), pool.substeps)
    params[P_HAND_GAP] = HAND_GAP_M
    one_audible = np.zeros((1, n))
    one_audible[0, :m] = bowl.radiation_weight  # a load multiplies them by the microphones' gains
    one_play = np.array([[bowl.play_force_n, bowl.play_speed_m_per_s,
                          min(bowl.frequency_a_hz[0], bowl.frequency_b_hz[0])]])
    stack = lambda a, b: np.ascontiguousarray(np.concatenate([a, b]))  # noqa: E731
    desc = stack(desc, [[len(modal), len(pairs), 0.0, bowl.radius_m]])
    maps = [mapper.cfg, mapper.st, mapper.vs, mapper.chan, mapper.bank.note_table, stack(mapper.play, one_play),
            desc, stack(audible, one_audible), stack(modal, one_modal), stack(orders, one_orders),
            stack(pairs, params[None]), mapper.out, *new_room(RATE_RANGE[1])]
    return list(pool.arrays), maps, mapper.bank


def write_sources(folder, voices=DEFAULT_VOICES, mapping=None, cpu=DEFAULT_CPU) -> None:
    """``singingbowl_dsp.h`` and ``singingbowl_data.cpp`` in ``folder``."""
    from ..arrays import BLOCK_ARRAYS, FIELD
    from .dsp import MAP_ARRAYS
    from .. import commands as C
    from ..table import SLOTS, TABLE_LEN
    from .dsp import RATE_RANGE
    from .params import (INTEGERS, LOG_TAPER, PLAYER_CONTROLS, PLUGIN_PARAMETERS, TOGGLE_LABELS, TOGGLES,
                         ZERO_LABELS, plugin_parameters)
    from .. import view as V
    from . import window
    from .programs import programs

    folder = Path(folder)

    block0, map0, bank = instrument_at(BAKED_RATE, voices, mapping)

    def info(arrays, names):
        rows = []
        for name, a in zip(names, arrays):
            dims = list(a.shape) + [0] * (4 - a.ndim)
            rows.append(f"    {{{a.size}, {a.ndim}, {{{', '.join(str(d) for d in dims)}}}}},  /* {name} */")
        return "\n".join(rows)

    block_names = [row[0] for row in BLOCK_ARRAYS]
    map_names = [row[0] for row in MAP_ARRAYS]
    params, labels = [], []
    for pid, name, unit, lo, hi, default, what, names in plugin_parameters(bank):
        if names:
            labels.append(f"static const char* const SB_LABELS_{pid}[] = {{{', '.join(_c_text(x) for x in names)}}};")
        params.append(f'    {{"{name}", "{pid}", "{unit}", {lo!r}f, {hi!r}f, {default!r}f, {int(pid in TOGGLES)}, '
                      f'{int(pid in INTEGERS)}, {len(names)}, {f"SB_LABELS_{pid}" if names else "0"}, '
                      f'{int(pid in LOG_TAPER)}, {int(pid in PLAYER_CONTROLS)}, '
                      f'{_c_text(TOGGLE_LABELS.get(pid, ("", ""))[0])}, {_c_text(TOGGLE_LABELS.get(pid, ("", ""))[1])}, '
                      f'{_c_text(ZERO_LABELS.get(pid, ""))}}},'
                      f"  /* {what} */")
    params = "\n".join(params)
    view_fields = "\n".join(f"#define SB_VF_{name.upper()} {k}  /* {what} */"
                             for k, (name, what) in enumerate(V.VIEW_FIELDS))
    presets = programs(bank)
    program_names = ", ".join(_c_text(name) for name, _ in presets)
    program_values = ",\n".join("    {" + ", ".join(f"{v!r}f" for v in values) + "}" for _, values in presets)
    header = f"""/* Generated by `singingbowl plugin build` from the instrument's tables: do not edit. */
#ifndef SINGINGBOWL_DSP_H
#define SINGINGBOWL_DSP_H
#include <stdint.h>

#define SB_VOICES {voices}
#define SB_CHANNELS {block0[FIELD.azimuths].shape[0]}
#define SB_MAX_BLOCK {MAX_BLOCK}
#define SB_SLOTS {SLOTS}
#define SB_N_BLOCK_ARRAYS {len(BLOCK_ARRAYS)}
#define SB_TABLE_LEN {TABLE_LEN}
#define SB_N_MAP_ARRAYS {len(MAP_ARRAYS)}
#define SB_MAP_TABLE_LEN {len(MAP_ARRAYS) * SLOTS}
#define SB_BAKED_RATE {BAKED_RATE!r}
#define SB_RATE_MIN {RATE_RANGE[0]!r}
#define SB_RATE_MAX {RATE_RANGE[1]!r}
#define SB_N_PARAMS {len(PLUGIN_PARAMETERS)}
#define SB_N_PROGRAMS {len(presets)}
/* the CPU level the DSP object was emitted for (plugin build --cpu) */
{cpu_check_code(cpu)}
/* the global controls (commands.G_*): the smoothed gain and its target */
#define SB_GLOB_ARRAY {FIELD.glob}
#define SB_G_GAIN {C.G_GAIN}
#define SB_G_GAIN_T {C.G_GAIN_T}
/* the window's layout at scale 1 (singingbowl.synth.plugin.window), pixels */
{window.header_defines()}
/* what sb_view writes (singingbowl.synth.view): globals, then per voice */
#define SB_VIEW_LEN {V.view_length(voices)}
#define SB_VIEW_GLOBAL {V.N_VIEW_GLOBAL}
#define SB_VIEW_FIELDS {V.N_VIEW_FIELDS}
#define SB_VG_SOUNDING {V.VG_SOUNDING}
{view_fields}

/* one array: elements (8 bytes each), dimensions, shape */
typedef struct {{ int64_t count; int ndim; int64_t dims[4]; }} SbArray;
/* one host parameter; a list parameter's values are 0 .. n_labels - 1, named by labels */
typedef struct {{ const char* name; const char* symbol; const char* unit; float min, max, def; int is_toggle;
                 int is_integer; int n_labels; const char* const* labels; int is_log; int is_player;
                 const char* off_label; const char* on_label; const char* zero_label; }} SbParam;
/* (is_log: the window's control moves on a log scale; is_player: one a player reaches for, shown first;
   off_label, on_label: a toggle's two values; zero_label: what 0 means where it is not a number) */

{chr(10).join(labels)}

static const SbArray SB_BLOCK_ARRAYS[SB_N_BLOCK_ARRAYS] = {{
{info(block0, block_names)}
}};
static const SbArray SB_MAP_ARRAYS[SB_N_MAP_ARRAYS] = {{
{info(map0, map_names)}
}};
static const SbParam SB_PARAMS[SB_N_PARAMS] = {{
{params}
}};
/* the presets the host lists: their names and every parameter's value */
static const char* const SB_PROGRAM_NAMES[SB_N_PROGRAMS] = {{{program_names}}};
static const float SB_PROGRAM_VALUES[SB_N_PROGRAMS][SB_N_PARAMS] = {{
{program_values}
}};

#ifdef __cplusplus
extern "C" {{
#endif
/* the baked instrument per array (NULL: zeros), at SB_BAKED_RATE; sb_rate makes it any other rate's */
extern const void* const SB_BLOCK_INIT[SB_N_BLOCK_ARRAYS];
extern const void* const SB_MAP_INIT[SB_N_MAP_ARRAYS];
/* the compiled entries (Numba's calling convention: status, result pointer, exception slot) */
int32_t sb_render_numba(int32_t* result, void** exc, void* table, void* out, int64_t frames);
int32_t sb_midi_numba(int32_t* result, void** exc, void* table, void* mtable, int64_t status, int64_t d1,
                      int64_t d2);
int32_t sb_param_numba(int32_t* result, void** exc, void* table, void* mtable, int64_t index, double value);
int32_t sb_rate_numba(int32_t* result, void** exc, void* table, void* mtable, double rate);
int32_t sb_room_numba(int32_t* result, void** exc, void* table, void* mtable, void* out, int64_t frames);
int32_t sb_view_numba(int32_t* result, void** exc, void* table, void* out);
#ifdef __cplusplus
}}
#endif

static inline int32_t sb_render(void* table, void* out, int64_t frames)
{{ int32_t r = 0; void* e = 0; return sb_render_numba(&r, &e, table, out, frames) ? -1 : r; }}
static inline int32_t sb_midi(void* table, void* mtable, int64_t status, int64_t d1, int64_t d2)
{{ int32_t r = 0; void* e = 0; return sb_midi_numba(&r, &e, table, mtable, status, d1, d2) ? -1 : r; }}
static inline int32_t sb_param(void* table, void* mtable, int64_t index, double value)
{{ int32_t r = 0; void* e = 0; return sb_param_numba(&r, &e, table, mtable, index, value) ? -1 : r; }}
static inline int32_t sb_rate(void* table, void* mtable, double rate)
{{ int32_t r = 0; void* e = 0; return sb_rate_numba(&r, &e, table, mtable, rate) ? -1 : r; }}
static inline int32_t sb_room(void* table, void* mtable, void* out, int64_t frames)
{{ int32_t r = 0; void* e = 0; return sb_room_numba(&r, &e, table, mtable, out, frames) ? -1 : r; }}
static inline int32_t sb_view(void* table, double* out)
{{ int32_t r = 0; void* e = 0; return sb_view_numba(&r, &e, table, out) ? -1 : r; }}
#endif
"""
    (folder / "singingbowl_dsp.h").write_text(header)
    parts = ['/* Generated by `singingbowl plugin build`: the instrument at rest and its MIDI bank. */\n',
             '#include "singingbowl_dsp.h"\n\n']
    block_refs, map_refs = [], []
    for name, a in zip(block_names, block0):
        if name != "stats" and np.any(a != 0):
            parts.append(_c_array(f"b_{name}", a))
            block_refs.append(f"b_{name}")
        else:
            block_refs.append("0")
    for name, a in zip(map_names, map0):
        if name != "out" and (np.any(a != 0) or np.any(np.isnan(a))):
            parts.append(_c_array(f"m_{name}", a))
            map_refs.append(f"m_{name}")
        else:
            map_refs.append("0")
    parts.append("extern \"C\" const void* const SB_BLOCK_INIT[SB_N_BLOCK_ARRAYS] = {"
                 + ", ".join(block_refs) + "};\n")
    parts.append("extern \"C\" const void* const SB_MAP_INIT[SB_N_MAP_ARRAYS] = {"
                 + ", ".join(map_refs) + "};\n")
    (folder / "singingbowl_data.cpp").write_text("".join(parts))


# -- the build ----------------------------------------------------------------------------------------------

def check_tools(ui: bool = False, system: str = "linux") -> None:
    """Raise :class:`PluginBuildError` naming what to install when a part is missing (``ui``: the window's
    OpenGL and X11 headers too; ``system`` "windows": MinGW-w64)."""
    if system not in TARGETS:
        raise PluginBuildError(f"--target {system!r}: the target is one of {', '.join(TARGETS)}")
    if system == "windows":
        for tool in (MINGW_CC, MINGW_CXX, "x86_64-w64-mingw32-objdump"):
            if shutil.which(tool) is None:
                raise PluginBuildError(f"{tool} is missing: install MinGW-w64 (Debian/Ubuntu: apt-get install "
                                       "g++-mingw-w64-x86-64 binutils-mingw-w64-x86-64)")
    if not (DPF_PATH / "Makefile.plugins.mk").exists():
        raise PluginBuildError(f"DPF is missing ({DPF_PATH}/Makefile.plugins.mk): install it "
                               "(Debian/Ubuntu: apt-get install dpf-source) or set DPF_PATH to a DPF checkout")
    for tool, package in (("g++", "g++"), ("gcc", "gcc"), ("make", "make"), ("nm", "binutils")):
        if shutil.which(tool) is None:
            raise PluginBuildError(f"{tool} is missing: install it (Debian/Ubuntu: apt-get install {package})")
    if ui and system == "linux":
        for pc, package in (("gl", "libgl-dev"), ("x11", "libx11-dev")):
            found = shutil.which("pkg-config") and subprocess.run(["pkg-config", "--exists", pc]).returncode == 0
            if not found:
                raise PluginBuildError(f"the plugin's window needs {package} (and pkg-config): install them "
                                       f"(Debian/Ubuntu: apt-get install pkg-config {package}), or build without "
                                       "it: singingbowl plugin build --no-ui")


#: DPF's VST3 wrapper turns a host's controller change (VST3 carries MIDI controllers as parameters,
#: normalised 0..1) back into a 7-bit value by truncation: with a host that normalises in single
#: precision (JUCE: pedalboard, and many DAWs) 67 of the 128 values arrive one lower (100 as 99).
#: The build uses a copy of DPF that rounds instead.
#: what the build changes in DPF 1.6's VST3 wrapper (distrho/src/DistrhoPluginVST3.cpp): (text, replacement,
#: why); each applies where DPF still has the text (a DPF that has fixed it is left as it is)
DPF_VST3_PATCHES = (
    ("std::min(127, (int)(normalized * 127))", "std::min(127, (int)(normalized * 127 + 0.5))",
     "controller values rounded, not truncated: a host that normalises in single precision (JUCE) sent 67 of "
     "the 128 values one lower"),
    ("info->flags = V3_PARAM_CAN_AUTOMATE | V3_PARAM_IS_HIDDEN;\n            info->step_count = 127;",
     "info->flags = V3_PARAM_IS_HIDDEN;\n            info->step_count = 127;",
     "the 2080 hidden MIDI-controller parameters are not automatable: Ardour 7.3 marks every control past 512 "
     "automatable ones NotAutomatable, which were the instrument's own parameters (tools/ardour_study)"),
    ("        if (active)\n            fPlugin.activate();\n        else\n            fPlugin.deactivateIfNeeded();",
     "        if (active)\n        {\n            if (! fPlugin.isActive())\n                fPlugin.activate();\n"
     "        }\n        else\n            fPlugin.deactivateIfNeeded();",
     "setActive(true) on an active plugin is a no-op: JUCE (pedalboard) calls it again after setupProcessing, "
     "which DPF had reactivated itself, and DPF's assertion '! fIsActive' fired"),
    ("rindex <= kVst3InternalParameterMidiCC_end)", "rindex < kVst3InternalParameterMidiCC_end)",
     "the last MIDI-controller id is one before kVst3InternalParameterMidiCC_end, which is the first plugin "
     "parameter's (the Bowl): DPF took it for a controller, so the edit controller read it as 0 and refused to "
     "set it, and Ardour, which restores a session and reads the values back through the controller, put every "
     "saved Bowl back to the keyboard bank (found with tools/ardour_study: Puja, Force and Gain came back)"),
    ('d_stderr("DPF warning: asked to delete component while', 'd_debug("DPF warning: asked to delete component while',
     "JUCE (pedalboard) and Ardour's VST3 scanner release the component before the processor and controller "
     "interfaces they hold; DPF then keeps it until unload (its gComponentGarbage), which is what it is for: the "
     "message, printed at every unload, now only in DPF's debug builds"),
)


#: what the build changes in DPF 1.6's CLAP wrapper (distrho/src/DistrhoPluginCLAP.cpp), as above: found by
#: the hostile host (tests/hosts/clap_fuzz_host.c), which a host that sends anything crashed
DPF_CLAP_PATCHES = (
    ("    void setParameterValueFromEvent(const clap_event_param_value* const event)\n    {\n",
     "    void setParameterValueFromEvent(const clap_event_param_value* const event)\n    {\n"
     "        if (event->param_id >= fCachedParameters.numParams)\n            return;\n",
     "a parameter change with an id the plugin does not have is ignored: DPF wrote its value past the end of its "
     "cache (a segmentation fault within the first blocks of the hostile host)"),
    ("        DISTRHO_SAFE_ASSERT_UINT_RETURN(event->port_index == 0, event->port_index,);\n",
     "        if (event->port_index != 0)\n            return;  // another port's event: not this plugin's\n",
     "a note or MIDI event for another port is ignored quietly: DPF printed an assertion for each, on the audio "
     "thread"),
    ("#if DISTRHO_PLUGIN_WANT_STATE\n// ------------------------------------------------------------------------"
     "--------------------------------------------\n// plugin state\n",
     "#if 1  // singingbowl: the state extension without DPF's string states (its program and parameters)\n"
     "// ----------------------------------------------------------------------------------------------------"
     "----------------\n// plugin state\n",
     "the CLAP has a state (the program and every parameter, DPF's own format): without DISTRHO_PLUGIN_WANT_STATE "
     "DPF 1.6 leaves out clap.state, so a CLAP host saved nothing of the instrument and a project reopened at the "
     "defaults (its save and load functions are there and need no string states)"),
    ("   #if DISTRHO_PLUGIN_WANT_STATE\n    if (std::strcmp(id, CLAP_EXT_STATE) == 0)\n",
     "   #if 1  // singingbowl: the state extension, see the functions\n    if (std::strcmp(id, CLAP_EXT_STATE) == 0)\n",
     "the state extension is offered to the host (with the functions above)"),
)
#: the wrappers the patches are for
DPF_PATCHES = {"distrho/src/DistrhoPluginVST3.cpp": DPF_VST3_PATCHES,
               "distrho/src/DistrhoPluginCLAP.cpp": DPF_CLAP_PATCHES}


def _patched_dpf(dest) -> Path:
    """A copy of DPF with :data:`DPF_PATCHES` applied (or DPF itself where none applies)."""
    changed = {}
    for name, patches in DPF_PATCHES.items():
        text = (DPF_PATH / name).read_text()
        patched = text
        for old, new, _ in patches:
            patched = patched.replace(old, new)
        if patched != text:
            changed[name] = patched
    if not changed:
        return DPF_PATH
    shutil.copytree(DPF_PATH, dest, symlinks=True)
    for name, patched in changed.items():
        (dest / name).write_text(patched)
    return dest


#: extension interfaces DPF lists in the LV2 TTL whose ontology Debian does not ship: declared in the TTL, so
#: that lv2_validate finds them in range (KXStudio's programs interface: hosts such as Carla switch the
#: plugin's presets through it)
UNDECLARED_EXTENSIONS = ("http://kxstudio.sf.net/ns/lv2ext/programs#Interface",
                         "http://kxstudio.sf.net/ns/lv2ext/programs#UIInterface")


def _declare_extensions(ttl: Path) -> None:
    text = ttl.read_text()
    for uri in UNDECLARED_EXTENSIONS:
        if f"<{uri}>" in text and f"<{uri}> a lv2:ExtensionData" not in text:
            text += f"\n<{uri}> a lv2:ExtensionData .\n"
    ttl.write_text(text)


def _bank_map(bank_dir):
    """The MIDI map whose bank is every bowl preset in ``bank_dir`` (which is searched first)."""
    from singingbowl import load_bowl

    from ..midi import MidiMap

    folder = Path(bank_dir)
    if not folder.is_dir():
        raise PluginBuildError(f"--bank {folder}: not a folder (a folder of bowl presets, .toml)")
    files = sorted(set(folder.glob("*.toml")) | set(folder.glob("bowls/*.toml")))
    if not files:
        raise PluginBuildError(f"--bank {folder}: no .toml bowl presets in it (or in its bowls/ folder)")
    os.environ["SINGINGBOWL_PRESET_DIR"] = str(folder.resolve())
    names = []
    for f in files:
        bowl = load_bowl(f.stem)  # validated, found as the instrument finds it
        names.append((bowl.play_sung_hz if math.isfinite(bowl.play_sung_hz) else bowl.frequency_a_hz[0], f.stem))
    return MidiMap(bank=tuple(name for _, name in sorted(names)))


def writable_folder(folder: Path, option: str) -> Path:
    """``folder``, made if missing; :class:`PluginBuildError` naming ``option`` when it cannot be made or
    written (checked before anything is compiled)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PluginBuildError(f"{option} {folder}: cannot make the folder: {exc.strerror}") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise PluginBuildError(f"{option} {folder}: the folder is not writable")
    return folder


def build(out_dir, voices=DEFAULT_VOICES, bank_dir=None, install=False, ui=True, cpu=DEFAULT_CPU,
          system="linux", log=print) -> dict:
    """Build ``singingbowl.lv2/``, ``singingbowl.vst3/`` and ``singingbowl.clap`` into ``out_dir``.

    Returns the paths built, by format. ``install`` copies them to ``~/.lv2``, ``~/.vst3``
    and ``~/.clap``; ``ui`` builds the window in (``shell/SingingBowlUI.cpp``; the LV2's DSP and window
    then share one binary, ``singingbowl.so``, else ``singingbowl_dsp.so``); ``cpu`` is the CPU level of the
    DSP object (:data:`CPU_LEVELS`; the plugin checks it at load and stays silent, saying why, on a CPU
    without it); ``system`` "windows" cross-builds ``singingbowl.vst3`` and ``singingbowl.clap`` for Windows
    x86-64 with MinGW-w64 (the DSP object emitted as COFF from the same IR; ``install`` is Linux's only).
    Raises :class:`PluginBuildError` with a one-line reason."""
    import tempfile

    check_tools(ui, system)
    if system == "windows" and install:
        raise PluginBuildError("--install copies to this machine's ~/.lv2 ~/.vst3 ~/.clap: not with --target windows "
                               "(copy singingbowl.vst3 and singingbowl.clap to the Windows machine's plugin folders)")
    if cpu not in CPU_LEVELS:
        raise PluginBuildError(f"--cpu {cpu!r}: the CPU level is one of {', '.join(CPU_LEVELS)}")
    out_dir = writable_folder(Path(out_dir).resolve(), "-o")
    if install:  # where the plugins are copied: checked before the minutes of the build
        for kind in ("lv2", "vst3", "clap"):
            writable_folder(Path.home() / f".{kind}", "--install")
    # the build's files beside the plugins would be scanned by hosts (LV2_PATH): a folder of its own, removed
    # whether the build succeeds or not (a failure's reason is in the error)
    work = Path(tempfile.mkdtemp(prefix="singingbowl-plugin-"))
    try:
        built = _build_in(work, out_dir, voices, bank_dir, ui, cpu, system, log)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if install:
        home = Path.home()
        for kind, path in built.items():
            dest = home / f".{kind}" / path.name
            dest.parent.mkdir(parents=True, exist_ok=True)
            if dest.exists():
                shutil.rmtree(dest) if dest.is_dir() else dest.unlink()
            (shutil.copytree if path.is_dir() else shutil.copyfile)(path, dest)
            built[kind] = dest
    return built


def lv2_binary(ui: bool) -> str:
    """The LV2 bundle's binary: DSP and window in one (DPF's direct access), or the DSP alone."""
    return "singingbowl.so" if ui else "singingbowl_dsp.so"


def _build_in(work, out_dir, voices, bank_dir, ui, cpu, system, log) -> dict:
    mapping = _bank_map(bank_dir) if bank_dir else None
    for f in SHELL_FILES:
        shutil.copyfile(SHELL / f, work / f)
    dpf = _patched_dpf(work / "dpf")
    log(f"compiling the instrument's block and MIDI map to a native object for {cpu} ({system}) ...")
    symbols = dsp_object(work / "singingbowl_dsp.o", cpu, system)
    log(f"  needs only: {', '.join(symbols)}")
    log(f"baking the instrument ({voices} voice{'' if voices == 1 else 's'}; its rows for any rate are computed "
        "at activation) ...")
    write_sources(work, voices, mapping, cpu)
    log(f"building LV2, VST3 and CLAP with DPF{' and their window' if ui else ' (no window)'} ...")
    # the temporary build folder is not written into the binaries (DPF's assertions name their files)
    prefix = f"-ffile-prefix-map={work}=singingbowl-build"
    env = dict(os.environ, CFLAGS=f"{os.environ.get('CFLAGS', '')} {prefix}".strip(),
               CXXFLAGS=f"{os.environ.get('CXXFLAGS', '')} {prefix}".strip())
    extra = []
    if system == "windows":
        # MinGW-w64; its C and C++ runtimes and winpthreads linked in, so that the DLLs import only Windows' own
        # libraries (KERNEL32, msvcrt, USER32, GDI32, OPENGL32 ...)
        env.update(CC=MINGW_CC, CXX=MINGW_CXX, AR="x86_64-w64-mingw32-ar",
                   LDFLAGS=f"{os.environ.get('LDFLAGS', '')} -static -static-libgcc -static-libstdc++".strip())
        extra = ["WINDOWS=true", "SB_TARGETS=vst3 clap"]
    run = subprocess.run(["make", "-C", str(work), f"DPF_PATH={dpf}", f"DPF_TARGET_DIR={out_dir}",
                          f"DPF_BUILD_DIR={work / 'obj'}", "SKIP_STRIPPING=true", f"SB_UI={int(bool(ui))}", *extra,
                          "-j2"], capture_output=True, text=True, env=env)
    if run.returncode != 0:
        tail = "\n".join((run.stdout + run.stderr).strip().splitlines()[-15:])
        raise PluginBuildError(f"the plugin's C++ build failed:\n{tail}")
    if system == "windows":
        built = {"vst3": out_dir / "singingbowl.vst3", "clap": out_dir / "singingbowl.clap"}
        for kind, path in built.items():
            if not path.exists():
                raise PluginBuildError(f"the {kind} plugin was not made ({path})")
        check_windows_binaries(built)
        return built
    gen = work / "lv2_ttl_generator"
    subprocess.run(["gcc", str(dpf / "utils/lv2-ttl-generator/lv2_ttl_generator.c"), "-ldl", "-o", str(gen)],
                   check=True, capture_output=True)
    lv2 = out_dir / "singingbowl.lv2"
    binary = lv2_binary(ui)
    subprocess.run([str(gen), f"./{binary}"], cwd=lv2, check=True, capture_output=True)
    for ttl in (lv2 / binary.replace(".so", ".ttl"), lv2 / "manifest.ttl"):  # the window's UI is in the manifest
        _declare_extensions(ttl)
    built = {"lv2": lv2, "vst3": out_dir / "singingbowl.vst3", "clap": out_dir / "singingbowl.clap"}
    for kind, path in built.items():
        if not path.exists():
            raise PluginBuildError(f"the {kind} plugin was not made ({path})")
    return built
