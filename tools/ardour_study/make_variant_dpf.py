"""make_variant_dpf.py VARIANT: a copy of Debian's DPF at /tmp/ardour-study/dpf-VARIANT with one candidate fix.
  ccnoauto : the 2080 MIDI-CC parameters lose V3_PARAM_CAN_AUTOMATE (kept as hidden params + IMidiMapping, so hosts
             still deliver CC/pressure/bend; Ardour 7.3 then skips them: 7 parameters, all automatable)
  nocc     : no MIDI-CC parameters at all (kVst3InternalParameterMidiCC range empty, IMidiMapping answers false):
             VST3 hosts can then send no CC / channel pressure / pitch bend (VST3 has no CC events)
Build: DPF_PATH=/tmp/ardour-study/dpf-VARIANT singingbowl plugin build -o DIR"""
import shutil, sys
from pathlib import Path
v = sys.argv[1]
src, dst = Path("/usr/share/dpf"), Path(f"/tmp/ardour-study/dpf-{v}")
if dst.exists(): shutil.rmtree(dst)
shutil.copytree(src, dst, symlinks=True)
cpp = dst / "distrho/src/DistrhoPluginVST3.cpp"; hpp = dst / "distrho/src/DistrhoPluginVST.hpp"
t, h = cpp.read_text(), hpp.read_text()
def sub(s, old, new):
    assert s.count(old) == 1, old
    return s.replace(old, new)
if v == "ccnoauto":
    t = sub(t, "info->flags = V3_PARAM_CAN_AUTOMATE | V3_PARAM_IS_HIDDEN;\n            info->step_count = 127;",
               "info->flags = V3_PARAM_IS_HIDDEN;\n            info->step_count = 127;")
elif v == "nocc":
    h = sub(h, "kVst3InternalParameterMidiCC_start + 130*16,", "kVst3InternalParameterMidiCC_start + 0,")
    t = sub(t, "        *id = kVst3InternalParameterMidiCC_start + channel * 130 + cc;\n        return V3_TRUE;",
               "        (void)id;\n        return V3_FALSE;")
else:
    sys.exit("unknown variant")
cpp.write_text(t); hpp.write_text(h); print("made", dst)
