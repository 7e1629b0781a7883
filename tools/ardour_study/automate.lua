-- ardour7-lua automate.lua : an automation lane (state Play) on one plugin parameter of one track's
-- instrument in a saved session. Environment: SB_SESSION_DIR, SB_SESSION_NAME; SB_TRACK (0-based track
-- index), SB_PARAM (the plugin parameter's index: the k-th input control; Ardour's automation id is the
-- port's number, which for an LV2 counts the audio and MIDI ports too), SB_POINTS ("sample:value,...").
local dir  = os.getenv("SB_SESSION_DIR")
local name = os.getenv("SB_SESSION_NAME")
local track = tonumber(os.getenv("SB_TRACK") or "0")
local param = tonumber(os.getenv("SB_PARAM"))
AudioEngine:set_backend("None (Dummy)", "", "")
assert(load_session(dir, name), "could not load the session " .. dir .. "/" .. name)
local k = 0
local done = false
for t in Session:get_tracks():iter() do
  if k == track then
    local insert = t:nth_plugin(0):to_insert()
    local pl = insert:plugin(0)
    local port, n = nil, 0
    for j = 0, pl:parameter_count() - 1 do
      if pl:parameter_is_control(j) and pl:parameter_is_input(j) then
        if n == param then port = j break end
        n = n + 1
      end
    end
    assert(port, "the instrument has no parameter " .. param)
    local auto = insert:to_automatable()
    local ac = auto:automation_control(Evoral.Parameter(ARDOUR.AutomationType.PluginAutomation, 0, port), true)
    assert(not ac:isnil(), "the instrument has no parameter " .. param)
    local al = ac:alist()
    for at, value in string.gmatch(os.getenv("SB_POINTS"), "([%d.]+):([-%d.]+)") do
      al:add(Temporal.timepos_t(tonumber(at)), tonumber(value), false, true)
    end
    ac:set_automation_state(ARDOUR.AutoState.Play)
    print("automated", ac:name(), al:size())
    done = true
  end
  k = k + 1
end
assert(done, "no track " .. track)
Session:save_state("", false, false, false, false, false)
close_session()
quit()
