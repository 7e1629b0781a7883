-- ardour7-lua export_delay.lua: load SB_SESSION_DIR/SB_SESSION_NAME, wait SB_DELAY_MS, export the session range
-- (FLAC 24-bit preset, normalized: use only to tell silent from present) to SB_OUT_DIR/SB_OUT_NAME.flac
local dir, name = os.getenv("SB_SESSION_DIR"), os.getenv("SB_SESSION_NAME")
local delay = tonumber(os.getenv("SB_DELAY_MS") or "0")
local s = load_session(dir, name)
assert(s, "load_session failed")
if delay > 0 then ARDOUR.LuaAPI.usleep(delay * 1000) end
local e = Session:simple_export()
e:set_preset("e379c6d0-9761-413a-86fd-91bf19655dbd")
e:set_folder(os.getenv("SB_OUT_DIR"))
e:set_name(os.getenv("SB_OUT_NAME"))
print("export:", e:run_export())
close_session()
quit()
