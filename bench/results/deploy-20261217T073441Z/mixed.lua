-- 90 % GET of the cached table, 10 % POST of a table never asked for before (a droplet radius
-- unique to this thread and request), so each POST is one real computation.
local counter = 0
local tid = 0
local threads = {}
function setup(thread)
  tid = tid + 1
  thread:set("tid", tid)
  table.insert(threads, thread)
end
function init(args)
  math.randomseed(os.time() + tid * 7919)
end
function request()
  counter = counter + 1
  if counter % 10 == 0 then
    local r = string.format("%.9f", 1.0 + tid * 0.1 + counter * 1e-9 + math.random() * 1e-6)
    local body = '{"distribution":"mono:r_um=' .. r .. '","wavelengths_nm":"500:600:3",'
      .. '"angles_deg":"170:180:11","index":"water","temperature_c":10,"tolerance":1e-3,"precision":"f32"}'
    return wrk.format("POST", "/v1/luts", {["Content-Type"] = "application/json"}, body)
  end
  return wrk.format("GET", "/v1/luts/5384580b386a1d3ec464956d13d7bd61a6cf03a21e988fd092b88dc04e365cfe")
end
