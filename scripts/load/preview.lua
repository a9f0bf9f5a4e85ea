-- wrk script: each request is the web app's preview call (POST /api/preview) with a
-- different text, on the GIF named by $WAKEY_GIF. Counts answers per HTTP status and
-- keeps the server's own time of each successful generation (timing_ms.server), then
-- writes everything as JSON to $WAKEY_WRK_OUT.

local gif = os.getenv("WAKEY_GIF") or error("set WAKEY_GIF to the upload id")
local words = { "Wakey", "Hello", "Good", "morning", "UIST", "Hi", "hop", "jump", "wave", "text",
                "moves", "Bounce", "yay", "ok", "Meme", "sticker", "dance", "zip", "Qu", "AV" }
local counter = 0
-- Back-off after a 503 "busy", in ms (0: retry at once). A client of a busy server waits a
-- moment, as a person does after the web app says "busy"; each 503 owes one pause, taken
-- before the thread's next request.
local backoff = tonumber(os.getenv("WAKEY_BACKOFF_MS") or "0")
local owed = 0
statuses = {}
server_ms = {}

local threads = {}
function setup(thread)
  thread:set("id", #threads + 1)
  table.insert(threads, thread)
end

function init(args)
  math.randomseed(id * 7919)
end

function request()
  counter = counter + 1
  local n = math.random(1, 3)
  local t = {}
  for i = 1, n do t[i] = words[math.random(#words)] end
  -- A number makes most texts new, so shaping is not always a cache hit.
  local text = table.concat(t, " ") .. " " .. tostring((id * 1000003 + counter) % 997)
  local body = '{"gif":"' .. gif .. '","text":{"text":"' .. text .. '","size":'
    .. tostring(64 + math.random(0, 64)) .. '},"params":{"alpha":' .. tostring(1 + math.random(0, 3)) .. '}}'
  return wrk.format("POST", "/api/preview", { ["Content-Type"] = "application/json" }, body)
end

function delay()
  if owed > 0 then
    owed = owed - 1
    return math.random(math.floor(backoff / 2), backoff + math.floor(backoff / 2))
  end
  return 0
end

function response(status, headers, body)
  if status == 503 and backoff > 0 then owed = owed + 1 end
  local k = tostring(status)
  statuses[k] = (statuses[k] or 0) + 1
  if status == 200 then
    -- "server" is the last timing key; search the tail of the body only.
    local tail = body:sub(-400)
    local ms = tail:match('"server":([%d%.eE%-]+)')
    if ms then server_ms[#server_ms + 1] = tonumber(ms) end
  end
end

local function quantile(sorted, q)
  if #sorted == 0 then return nil end
  local i = math.max(1, math.min(#sorted, math.ceil(q * #sorted)))
  return sorted[i]
end

local function num(v)
  if v == nil or v ~= v then return "null" end
  return string.format("%.3f", v)
end

function done(summary, latency, requests)
  local all_status, all_ms = {}, {}
  for _, t in ipairs(threads) do
    for k, v in pairs(t:get("statuses")) do all_status[k] = (all_status[k] or 0) + v end
    for _, v in ipairs(t:get("server_ms")) do all_ms[#all_ms + 1] = v end
  end
  table.sort(all_ms)
  local st = {}
  for k, v in pairs(all_status) do st[#st + 1] = '"' .. k .. '":' .. v end
  local e = summary.errors
  local lat = {}
  for _, p in ipairs({ 50, 90, 99, 99.9 }) do
    lat[#lat + 1] = '"p' .. tostring(p) .. '_ms":' .. num(latency:percentile(p) / 1000)
  end
  local out = "{"
    .. '"duration_s":' .. num(summary.duration / 1e6)
    .. ',"requests":' .. summary.requests
    .. ',"bytes":' .. summary.bytes
    .. ',"errors":{"connect":' .. e.connect .. ',"read":' .. e.read .. ',"write":' .. e.write
    .. ',"status":' .. e.status .. ',"timeout":' .. e.timeout .. '}'
    .. ',"statuses":{' .. table.concat(st, ",") .. '}'
    .. ',"latency_all":{' .. table.concat(lat, ",") .. ',"mean_ms":' .. num(latency.mean / 1000)
    .. ',"max_ms":' .. num(latency.max / 1000) .. '}'
    .. ',"server_ms_200":{"count":' .. #all_ms .. ',"p50_ms":' .. num(quantile(all_ms, 0.5))
    .. ',"p99_ms":' .. num(quantile(all_ms, 0.99)) .. ',"max_ms":' .. num(all_ms[#all_ms]) .. '}'
    .. "}"
  local path = os.getenv("WAKEY_WRK_OUT")
  if path then
    local f = assert(io.open(path, "w"))
    f:write(out, "\n")
    f:close()
  end
  io.write(out, "\n")
end
