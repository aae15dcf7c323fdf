// The teaching page: talks to the service's /v1 API (docs/openapi.yaml) and follows its
// server-sent events. Plain JavaScript, no framework.
"use strict";

// The token, when the service needs one, comes in the page's address: /?token=T.
const token = new URLSearchParams(location.search).get("token");
// The outline colours of the scene preview (std-adapter/src/scene/preview.rs).
const PALETTE = ["#e6194b", "#3cb44b", "#ffe119", "#0082c8", "#f58230", "#911eb4", "#46f0f0", "#f032e6"];

const $ = (id) => document.getElementById(id);
const state = { item: null, object: null };

/** Calls the API; resolves to the JSON answer, rejects with the service's error message. */
async function api(method, path, body) {
  const headers = {};
  if (token) headers.Authorization = "Bearer " + token;
  const response = await fetch(path, { method, headers, body });
  const json = await response.json().catch(() => ({ error: response.statusText }));
  if (!response.ok) throw new Error(json.error || response.statusText);
  return json;
}

function showError(e) { $("error").textContent = e ? String(e.message || e) : ""; }

function labelText(recognition) {
  return recognition.label === null ? "unknown" : recognition.label;
}

/** Shows a recent item: its preview and one button per object over it. */
function showItem(item) {
  const same = state.item !== null && state.item.id === item.id;
  state.item = item;
  const stage = $("stage");
  stage.querySelectorAll(".object").forEach((b) => b.remove());
  const img = $("preview");
  img.hidden = false;
  img.alt = item.kind === "frame" ? `frame ${item.id}` : `view ${item.id}`;
  img.src = `/v1/items/${item.id}/preview.png` + (token ? `?token=${encodeURIComponent(token)}` : "");
  $("item-caption").textContent = item.kind === "frame"
    ? `Frame ${item.id}: ${item.objects.length} object(s) on the table.`
    : `Object view ${item.id}.`;
  const place = () => {
    const scale = img.clientWidth / item.size[0];
    stage.querySelectorAll(".object").forEach((b) => b.remove());
    for (const o of item.objects) {
      const button = document.createElement("button");
      const name = labelText(o.recognition);
      button.type = "button";
      button.className = "object" + (o.recognition.label === null ? " unknown" : "");
      button.dataset.index = o.index;
      button.style.setProperty("--colour", item.kind === "frame" ? PALETTE[(o.index - 1) % PALETTE.length] : PALETTE[0]);
      button.style.left = o.bbox[0] * scale + "px";
      button.style.top = o.bbox[1] * scale + "px";
      button.style.width = (o.bbox[2] - o.bbox[0] + 1) * scale + "px";
      button.style.height = (o.bbox[3] - o.bbox[1] + 1) * scale + "px";
      button.setAttribute("aria-pressed", String(state.object === o.index));
      button.setAttribute("aria-label", `object ${o.index}: ${name}`);
      const tag = document.createElement("span");
      tag.textContent = `${o.index} ${name}`;
      button.append(tag);
      button.addEventListener("click", () => pick(o.index));
      stage.append(button);
    }
  };
  img.onload = place;
  if (img.complete && img.naturalWidth) place();
  const still = same && item.objects.find((o) => o.index === state.object);
  pick(still ? still.index : item.objects.length === 1 ? 1 : null, false);
}

/** Picks object `index` of the shown item (null: none). */
function pick(index, focus = true) {
  state.object = index;
  document.querySelectorAll(".object").forEach((b) =>
    b.setAttribute("aria-pressed", String(Number(b.dataset.index) === index)));
  const o = state.item && state.item.objects.find((x) => x.index === index);
  $("selected").textContent = o
    ? `Picked object ${o.index} of ${state.item.kind} ${state.item.id} (${o.points} points).`
    : "No object picked.";
  showAnswer(o ? o.recognition : null);
  if (o && focus) $("label").focus();
}

function showAnswer(r) {
  const body = $("members").tBodies[0];
  body.replaceChildren();
  if (!r) { $("answer-text").textContent = "—"; return; }
  $("answer-text").innerHTML = "";
  const strong = document.createElement("strong");
  strong.textContent = labelText(r);
  if (r.label === null) strong.className = "unknown-text";
  $("answer-text").append(strong, document.createTextNode(
    r.members.length ? ` — ${r.votes} of ${r.members.length} members agree` : " — the memory knows nothing yet"));
  for (const m of r.members) {
    const row = body.insertRow();
    row.insertCell().textContent = m.member;
    row.insertCell().textContent = m.label === null ? "unknown" : m.label;
    const votes = row.insertCell(); votes.textContent = m.votes; votes.className = "num";
    const d = row.insertCell(); d.textContent = m.distance > 1e30 ? "—" : m.distance.toFixed(4); d.className = "num";
  }
}

async function refreshMemory() {
  const m = await api("GET", "/v1/memory");
  $("status").textContent = `memory ${m.memory}: ${m.categories.length} categories, version ${m.version}`;
  const head = $("categories").tHead;
  head.replaceChildren();
  const hr = head.insertRow();
  for (const h of ["category", ...m.members.map((x) => x.member), ""]) {
    const th = document.createElement("th"); th.scope = "col"; th.textContent = h; hr.append(th);
  }
  const body = $("categories").tBodies[0];
  body.replaceChildren();
  for (const c of m.categories) {
    const row = body.insertRow();
    row.insertCell().textContent = c.name;
    for (const n of c.instances) { const td = row.insertCell(); td.textContent = n; td.className = "num"; }
    const forget = document.createElement("button");
    forget.type = "button";
    forget.textContent = "Forget";
    forget.setAttribute("aria-label", `forget ${c.name}`);
    forget.addEventListener("click", async () => {
      if (!confirm(`Forget the category “${c.name}” and all its instances?`)) return;
      try { await api("DELETE", "/v1/categories/" + encodeURIComponent(c.name)); showError(null); }
      catch (e) { showError(e); }
    });
    row.insertCell().append(forget);
  }
}

async function refreshRecent(showNewest) {
  const r = await api("GET", "/v1/recent");
  const list = $("history");
  list.replaceChildren();
  for (const h of r.history) {
    const li = document.createElement("li");
    const a = document.createElement("span"); a.className = "a"; a.textContent = h.answer;
    li.append(document.createTextNode(h.question + " → "), a);
    list.append(li);
  }
  if (showNewest && r.items.length) showItem(r.items[0]);
}

/** Asks about the shown item's objects again (after a lesson the answers change). */
async function askAgain() {
  if (state.item) showItem(await api("POST", `/v1/items/${state.item.id}/recognize`));
}

async function lesson(route) {
  const label = $("label").value.trim();
  if (!state.item || state.object === null) throw new Error("pick an object first");
  if (!label) throw new Error("type the object's category");
  const q = new URLSearchParams({ label, item: state.item.id, object: state.object });
  await api("POST", `/v1/${route}?${q}`);
  $("label").value = "";
  await askAgain();
}

$("teach-form").addEventListener("submit", (e) => {
  e.preventDefault();
  lesson("teach").then(() => showError(null), showError);
});
$("correct").addEventListener("click", () => lesson("correct").then(() => showError(null), showError));

$("upload-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  const file = $("file").files[0];
  if (!file) return;
  const kind = document.querySelector("input[name=kind]:checked").value;
  try {
    const bytes = await file.arrayBuffer();
    const answer = await api("POST", kind === "frame" ? "/v1/scene" : "/v1/recognize", bytes);
    state.object = null;
    showItem(await api("GET", `/v1/items/${answer.item ?? answer.id}`));
    showError(null);
  } catch (err) { showError(err); }
});

function follow() {
  const events = new EventSource("/v1/events" + (token ? `?token=${encodeURIComponent(token)}` : ""));
  events.onopen = () => refreshMemory().catch(showError);
  events.onmessage = (m) => {
    const event = JSON.parse(m.data);
    if (event.event === "memory") refreshMemory().catch(showError);
    // An item posted by someone else (the robot) is shown at once.
    if (event.event === "item") refreshRecent(true).catch(showError);
    if (event.event === "history") refreshRecent(false).catch(showError);
  };
  events.onerror = () => { $("status").textContent = "connection lost, retrying…"; };
}

// The object buttons follow the preview's size.
window.addEventListener("resize", () => { if (state.item) showItem(state.item); });

refreshMemory().catch(showError);
refreshRecent(true).catch(showError);
follow();
