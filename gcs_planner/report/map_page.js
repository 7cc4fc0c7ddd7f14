// gcs-planner map.html: draws the page's JSON data (report/map_data.py) with Leaflet.
// Names from the field reach the DOM only as text (textContent), never as HTML.
(function () {
  'use strict';
  const D = JSON.parse(document.getElementById('gcs-data').textContent);
  const PALETTE = ['#1565c0', '#e65100', '#6a1b9a', '#00838f', '#ad1457', '#2e7d32', '#5d4037'];
  const GRID_NAME = 'Plain background, metre grid';
  const fmt = (x, n) => (x === undefined || x === null) ? '-' : Number(x).toFixed(n);

  // ---------------------------------------------------------------- DOM helpers (text only)
  function el(tag, cls, text) {
    const e = document.createElement(tag);
    if (cls) e.className = cls;
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function table(title, rows) {
    const box = el('div');
    box.appendChild(el('b', '', title));
    const t = el('table');
    for (const [k, v] of rows) {
      const tr = el('tr');
      tr.appendChild(el('td', '', k));
      tr.appendChild(el('td', '', v));
      t.appendChild(tr);
    }
    box.appendChild(t);
    return box;
  }
  function tagged(layer, attrs) {  // data attributes on the SVG path, for tests and styling
    layer.on('add', function () {
      const e = layer.getElement && layer.getElement();
      if (e) for (const k in attrs) e.setAttribute(k, attrs[k]);
    });
    return layer;
  }

  const map = L.map('gcs-map', {zoomSnap: 0.25, maxZoom: 22});
  L.control.scale({metric: true, imperial: false, maxWidth: 160}).addTo(map);

  // ---------------------------------------------------------------- metre grid (the offline background)
  const origin = L.latLng(D.origin);
  const GRID_STEPS = [1, 2, 5, 10, 20, 25, 50, 100, 200, 250, 500, 1000, 2000, 5000, 10000, 20000];
  const MetreGrid = L.Layer.extend({
    onAdd: function (m) {
      this._c = L.DomUtil.create('canvas', 'gcs-grid', m.getContainer());
      m.on('move zoom resize viewreset', this._draw, this);
      this._draw();
    },
    onRemove: function (m) {
      m.off('move zoom resize viewreset', this._draw, this);
      L.DomUtil.remove(this._c);
      this._c = null;
    },
    _draw: function () {
      const m = this._map, c = this._c;
      if (!c) return;
      const size = m.getSize(), dpr = window.devicePixelRatio || 1;
      c.width = size.x * dpr; c.height = size.y * dpr;
      c.style.width = size.x + 'px'; c.style.height = size.y + 'px';
      const g = c.getContext('2d');
      g.setTransform(dpr, 0, 0, dpr, 0, 0);
      g.fillStyle = '#f3f1ea'; g.fillRect(0, 0, size.x, size.y);
      // pixels per metre at the start's latitude (Web Mercator is conformal: the same both ways)
      const p0 = m.latLngToContainerPoint(origin);
      const east = L.latLng(origin.lat, origin.lng + 0.001);
      const pxPerM = (m.latLngToContainerPoint(east).x - p0.x) / m.distance(origin, east);
      const step = GRID_STEPS.find(s => s * pxPerM >= 70) || GRID_STEPS[GRID_STEPS.length - 1];
      const sp = step * pxPerM;
      g.font = '11px system-ui, sans-serif'; g.fillStyle = '#666';
      const line = (x0, y0, x1, y1, axis) => {
        g.strokeStyle = axis ? '#999' : '#d6d2c4'; g.lineWidth = axis ? 1.5 : 1;
        g.beginPath(); g.moveTo(x0, y0); g.lineTo(x1, y1); g.stroke();
      };
      for (let k = Math.ceil(-p0.x / sp); k <= Math.floor((size.x - p0.x) / sp); k++) {
        const x = Math.round(p0.x + k * sp) + 0.5;
        line(x, 0, x, size.y, k === 0);
        g.fillText((k * step) + ' m E', x + 3, 12);
      }
      for (let j = Math.ceil((p0.y - size.y) / sp); j <= Math.floor(p0.y / sp); j++) {
        const y = Math.round(p0.y - j * sp) + 0.5;
        line(0, y, size.x, y, j === 0);
        g.fillText((j * step) + ' m N', 3, y - 3);
      }
      c.dataset.stepM = step;
    }
  });

  // ---------------------------------------------------------------- basemaps and the online / offline decision
  // A tile server that wants a Referer gets none from a file:// page: offer it only over http(s).
  const fromFile = window.location.protocol === 'file:';
  const grid = new MetreGrid();
  const bases = {};
  for (const b of D.basemaps) {
    if (b.needs_referrer && fromFile) continue;
    const layer = L.tileLayer(b.url, {attribution: b.attribution, maxNativeZoom: b.max_native_zoom,
      maxZoom: 22, referrerPolicy: 'strict-origin-when-cross-origin'});
    layer._gcsName = b.name;
    bases[b.name] = layer;
  }
  bases[GRID_NAME] = grid;
  let preferred = Object.keys(bases).find(n => bases[n] !== grid) || null;
  const modeBox = L.DomUtil.create('div', 'gcs-mode checking', map.getContainer());
  modeBox.id = 'gcs-mode';
  L.DomEvent.disableClickPropagation(modeBox);
  let mode = 'checking', watch = null;
  function setMode(m, text) {
    mode = m;
    document.body.dataset.basemapMode = m;
    modeBox.className = 'gcs-mode ' + m;
    modeBox.textContent = text;
  }
  function stopWatch() {
    if (!watch) return;
    watch.layer.off('tileload', watch.ok).off('tileerror', watch.bad);
    clearTimeout(watch.timer);
    watch = null;
  }
  function goOffline(reason) {
    stopWatch();
    for (const n in bases) if (bases[n] !== grid && map.hasLayer(bases[n])) map.removeLayer(bases[n]);
    if (!map.hasLayer(grid)) map.addLayer(grid);
    setMode('offline', 'offline: no basemap (' + reason + ') \u2014 plain background, metre grid from the start');
  }
  // online once a tile loads; offline after 4 failed tiles before any loaded, or none within the timeout
  function watchTiles(layer) {
    stopWatch();
    setMode('checking', 'checking basemap: ' + layer._gcsName + '\u2026');
    let loaded = 0, failed = 0;
    const w = {layer: layer};
    w.ok = function () { loaded++; if (mode !== 'online') setMode('online', 'online: ' + layer._gcsName + ' basemap'); };
    w.bad = function () { failed++; if (loaded === 0 && failed >= 4) goOffline(failed + ' tiles failed'); };
    w.timer = setTimeout(function () {
      if (loaded === 0) goOffline('no tile in ' + (D.tile_timeout_ms / 1000) + ' s');
    }, D.tile_timeout_ms);
    layer.on('tileload', w.ok).on('tileerror', w.bad);
    watch = w;
  }
  function tryBasemap(name) {
    const layer = bases[name];
    if (!layer || layer === grid) return;
    if (map.hasLayer(grid)) map.removeLayer(grid);
    watchTiles(layer);  // listen first: the layer starts loading the moment it is added
    if (!map.hasLayer(layer)) map.addLayer(layer);
  }
  map.on('baselayerchange', function (e) {
    if (e.layer !== grid) { preferred = e.layer._gcsName; watchTiles(e.layer); return; }
    stopWatch();
    if (navigator.onLine === false) setMode('offline', 'offline: no basemap \u2014 plain background, metre grid from the start');
    else setMode('plain', 'plain background chosen \u2014 metre grid from the start');
  });
  window.addEventListener('offline', function () { if (mode !== 'plain') goOffline('the browser went offline'); });
  window.addEventListener('online', function () { if (mode === 'offline' && preferred) tryBasemap(preferred); });

  // ---------------------------------------------------------------- the field: boundary, obstacles, margins, fence
  const groups = {};
  for (const k of ['boundary', 'obstacles', 'margins', 'fence', 'route', 'checkpoints', 'relocations', 'track'])
    groups[k] = L.featureGroup();
  if (D.boundary) for (const p of D.boundary.polygons)
    L.polygon(p, {className: 'gcs-boundary', color: '#2e7d32', weight: 2, fill: false, interactive: false})
      .addTo(groups.boundary);
  for (const m of D.margins) for (const p of m.polygons)
    L.polygon(p, {className: 'gcs-margin', color: '#c62828', weight: 1, dashArray: '4 3', fillOpacity: 0.08,
      interactive: false}).addTo(groups.margins);
  for (const o of D.obstacles) for (const p of o.polygons)
    tagged(L.polygon(p, {className: 'gcs-obstacle', color: '#7f0000', weight: 1, fillColor: '#c62828',
      fillOpacity: 0.45}).bindTooltip(el('span', '', o.name), {sticky: true}), {'data-name': o.name})
      .addTo(groups.obstacles);
  for (const z of D.fence)
    L.polygon(z.ring, {className: 'gcs-fence ' + (z.inclusion ? 'gcs-fence-inclusion' : 'gcs-fence-exclusion'),
      color: z.inclusion ? '#00897b' : '#6d4c41', weight: 1.5, dashArray: '8 4', fill: false, interactive: false})
      .addTo(groups.fence);
  function pointMarker(p, letter, what) {
    return L.marker([p.lat, p.lon], {icon: L.divIcon({className: 'gcs-start', html: letter, iconSize: [16, 16]}),
      title: what + ': ' + p.name});
  }
  pointMarker(D.start, 'S', 'start').addTo(groups.boundary);
  if (D.finish) pointMarker(D.finish, 'F', 'finish').addTo(groups.boundary);

  // ---------------------------------------------------------------- info box (hover) and popups (click)
  const Info = L.Control.extend({options: {position: 'bottomright'}, onAdd: function () {
    const d = L.DomUtil.create('div', 'gcs-info');
    d.id = 'gcs-info';
    return d;
  }});
  const info = new Info().addTo(map).getContainer();
  function resetInfo() { info.replaceChildren(el('span', '', 'hover or click a checkpoint')); delete info.dataset.cp; }

  // a plan view -> one entry per visit, in visiting order
  function visitsOf(plan) {
    const moved = {};
    for (const r of plan.relocations) moved[r.cp] = r;
    return plan.order.map(function (cp, i) {
      const c = D.checkpoints[cp], r = moved[cp];
      const f = (D.flight && plan.id === D.shown_plan) ? D.flight.visits[i] : undefined;
      return {cp: cp, order: i, name: c.name, under: c.under_obstacle, original: [c.lat, c.lon],
        lat: r ? r.lat : c.lat, lon: r ? r.lon : c.lon, relocated: !!r, widened: r ? r.widened : false,
        offset_m: r ? r.offset_m : 0, coverage_loss_pct: r ? r.coverage_loss_pct : 0, flight: f};
    });
  }
  function visitBox(v, plan, n) {
    const rows = [['visit', (v.order + 1) + ' of ' + n],
      ['relocated', v.relocated ? (v.widened ? 'yes (searched beyond R)' : 'yes') : (v.under ? 'no (under an obstacle)' : 'no')],
      ['offset', fmt(v.offset_m, 1) + ' m'], ['coverage loss', fmt(v.coverage_loss_pct, 1) + ' %']];
    if (v.relocated && plan.search_radius_m !== null) rows.push(['search radius', fmt(plan.search_radius_m, 1) + ' m']);
    if (v.flight) rows.push(['flight', v.flight.status + (v.flight.closest_m !== null ?
      ' (closest ' + fmt(v.flight.closest_m, 1) + ' m, needs ' + fmt(v.flight.acceptance_radius_m, 1) + ' m)' : '')]);
    return table(v.name, rows);
  }

  // ---------------------------------------------------------------- a plan: route segments, checkpoints, relocations
  const plans = {};
  for (const p of D.plans) plans[p.id] = p;
  const groupColour = {};
  for (const p of D.plans) for (const s of p.route)
    if (!(s.group in groupColour)) groupColour[s.group] = PALETTE[Object.keys(groupColour).length % PALETTE.length];
  // each flown track (a fleet: one per vehicle and sortie) in its route's colour, black alone
  if (D.flight) for (const t of D.flight.tracks) if (t.latlon.length)
    tagged(L.polyline(t.latlon, {className: 'gcs-track', color: groupColour[t.group] || '#111', weight: 1.5,
      opacity: 0.9, interactive: false}), {'data-group': t.group}).addTo(groups.track);
  function arrowHead(from, to, lenM) {  // a V at `to` pointing away from `from`, lenM metres long
    const z = map.getZoom(), a = map.project(from, z), b = map.project(to, z);
    const dx = b.x - a.x, dy = b.y - a.y, n = Math.hypot(dx, dy) || 1;
    const side = L.latLng(to.lat, to.lng + 0.001);
    const l = lenM * (map.project(side, z).x - b.x) / map.distance(to, side), ux = dx / n, uy = dy / n;
    return [map.unproject(L.point(b.x - l * ux - 0.5 * l * uy, b.y - l * uy + 0.5 * l * ux), z), to,
      map.unproject(L.point(b.x - l * ux + 0.5 * l * uy, b.y - l * uy - 0.5 * l * ux), z)];
  }
  const STATUS_FILL = {reached: '#43a047', missed: '#e53935', unverified: '#9e9e9e'};
  function drawPlan(id) {
    const plan = plans[id];
    if (!plan) return false;
    groups.route.clearLayers(); groups.checkpoints.clearLayers(); groups.relocations.clearLayers();
    for (const s of plan.route)
      tagged(L.polyline(s.latlon, {className: 'gcs-route', color: groupColour[s.group],
        weight: D.flight ? 6 : 3, opacity: D.flight ? 0.45 : 0.9}), {'data-group': s.group, 'data-plan': plan.id})
        .bindTooltip(el('span', '', s.group + ' \u2014 ' + plan.label), {sticky: true}).addTo(groups.route);
    const visits = visitsOf(plan);
    for (const v of visits) {
      const cls = ['gcs-checkpoint'];
      if (v.relocated) cls.push('gcs-relocated');
      if (v.flight) cls.push('gcs-' + v.flight.status);
      const mk = tagged(L.circleMarker([v.lat, v.lon], {className: cls.join(' '),
        radius: v.flight && v.flight.status === 'missed' ? 8 : 6, color: '#0d2a4a', weight: 1.5,
        fillColor: v.flight ? STATUS_FILL[v.flight.status] : (v.relocated ? '#ffb300' : '#1e88e5'), fillOpacity: 0.95}),
        {'data-cp': v.cp, 'data-name': v.name, 'data-order': v.order + 1});
      mk.bindTooltip(el('span', '', (v.order + 1) + '\u00b7' + v.name),
        {permanent: true, direction: 'right', offset: [6, 0], className: 'gcs-cp-label'});
      mk.bindPopup(() => visitBox(v, plan, visits.length));
      mk.on('mouseover click', function () { info.replaceChildren(visitBox(v, plan, visits.length)); info.dataset.cp = v.cp; });
      mk.addTo(groups.checkpoints);
      if (!v.relocated) continue;
      const o = L.latLng(v.original), t = L.latLng(v.lat, v.lon);
      L.marker(o, {icon: L.divIcon({className: 'gcs-original', html: '\u00d7', iconSize: [16, 16]}),
        interactive: false, keyboard: false}).addTo(groups.relocations);
      if (plan.search_radius_m)
        L.circle(o, {radius: plan.search_radius_m, className: 'gcs-search-circle', color: '#ff8f00', weight: 1,
          dashArray: '3 3', fill: false, interactive: false}).addTo(groups.relocations);
      L.polyline([o, t], {className: 'gcs-reloc-arrow', color: '#ff6f00', weight: 1.5, interactive: false})
        .addTo(groups.relocations);
      L.polyline(arrowHead(o, t, 1.8), {className: 'gcs-reloc-arrowhead', color: '#ff6f00', weight: 1.5,
        interactive: false}).addTo(groups.relocations);
    }
    groups.track.eachLayer(l => l.bringToFront());
    resetInfo();
    document.body.dataset.plan = plan.id;
    const ci = document.getElementById('gcs-cand-info');
    ci.replaceChildren(table(plan.label, [['path', fmt(plan.path_length_m, 1) + ' m'],
      ['mean coverage loss', fmt(plan.coverage_loss_pct, 2) + ' %'], ['relocated', String(plan.relocations.length)]]));
    return true;
  }

  // ---------------------------------------------------------------- layer control, legend, first view
  const overlays = {'Boundary & start': groups.boundary, 'Obstacles': groups.obstacles};
  if (D.safety_margin_m !== null) overlays['Safety margin (' + D.safety_margin_m + ' m)'] = groups.margins;
  overlays['Geofence (' + D.fence_note + ')'] = groups.fence;
  overlays['Route'] = groups.route;
  overlays['Checkpoints'] = groups.checkpoints;
  overlays['Relocations (from \u00d7, search circle)'] = groups.relocations;
  if (D.flight) overlays['Flown track'] = groups.track;
  for (const k in overlays) overlays[k].addTo(map);
  L.control.layers(bases, overlays, {collapsed: window.innerWidth < 900, position: 'topright'}).addTo(map);

  const Legend = L.Control.extend({options: {position: 'bottomleft'}, onAdd: function () {
    const d = L.DomUtil.create('div', 'gcs-legend');
    d.id = 'gcs-legend';
    const row = (colour, text, style) => {
      const r = el('div'), i = el('i');
      i.style.borderColor = colour;
      if (style) i.style.borderTopStyle = style;
      r.append(i, text);
      d.appendChild(r);
    };
    for (const g in groupColour) row(groupColour[g], g);
    row('#c62828', 'obstacle; dashed: safety margin');
    row('#00897b', 'geofence: ' + D.fence_note, 'dashed');
    row('#ffb300', 'relocated checkpoint (\u00d7 where it was)');
    if (D.flight) {
      row('#111', 'flown track: ' + D.flight.summary);
      row('#43a047', 'reached'); row('#e53935', 'missed');
    }
    d.appendChild(el('div', 'gcs-muted', D.title + ' \u00b7 Leaflet ' + L.version));
    return d;
  }});
  new Legend().addTo(map);

  const fit = L.latLngBounds([origin]);
  if (D.boundary) for (const p of D.boundary.polygons) fit.extend(L.polygon(p).getBounds());
  for (const c of D.checkpoints) fit.extend([c.lat, c.lon]);
  for (const p of D.plans) for (const s of p.route) fit.extend(L.polyline(s.latlon).getBounds());
  map.fitBounds(fit, {padding: [20, 20]});
  drawPlan(D.shown_plan);

  if (navigator.onLine === false) goOffline('the browser reports no network');
  else if (!preferred) goOffline('no basemap configured');
  else tryBasemap(preferred);

  // ---------------------------------------------------------------- Pareto chart: choosing a candidate draws its route
  const candPlan = {};
  function selectCandidate(idx) {
    if (!candPlan[idx]) return false;
    for (const g of document.querySelectorAll('#gcs-chart g.gcs-selected')) g.classList.remove('gcs-selected');
    const g = document.getElementById('gcs-cand-' + idx);
    if (g) g.classList.add('gcs-selected');
    const sel = document.getElementById('gcs-cand-select');
    if (sel) sel.value = String(idx);
    drawPlan(candPlan[idx]);
    document.body.dataset.candidate = idx;
    return true;
  }
  if (D.pareto) {
    const sel = el('select');
    sel.id = 'gcs-cand-select';
    const byLength = D.pareto.candidates.filter(c => c.plan).sort((a, b) => a.path_length_m - b.path_length_m);
    for (const c of byLength) {
      candPlan[c.index] = c.plan;
      const opt = el('option', '', 'candidate ' + c.index + ': R ' + c.radius_m + ' m, w ' + c.d_weight + ', ' +
        fmt(c.path_length_m, 1) + ' m, ' + fmt(c.coverage_loss_pct, 2) + ' %' + (c.index === D.pareto.chosen ? ' (' + D.pareto.pick + ' pick)' : ''));
      opt.value = String(c.index);
      sel.appendChild(opt);
    }
    sel.addEventListener('change', () => selectCandidate(Number(sel.value)));
    document.getElementById('gcs-chart').after(sel);
    for (const c of D.pareto.candidates) {
      const g = document.getElementById('gcs-cand-' + c.index);
      if (!g) continue;
      const t = document.createElementNS('http://www.w3.org/2000/svg', 'title');
      t.textContent = 'candidate ' + c.index + ': R ' + c.radius_m + ' m, w ' + c.d_weight + ': ' +
        fmt(c.path_length_m, 1) + ' m, ' + fmt(c.coverage_loss_pct, 2) + ' % loss' + (c.dominated ? ' (dominated)' : '');
      g.appendChild(t);
      if (c.index === D.pareto.chosen) g.classList.add('gcs-pick');
      if (c.plan) { g.classList.add('gcs-clickable'); g.addEventListener('click', () => selectCandidate(c.index)); }
    }
    selectCandidate(D.pareto.chosen);
  }

  window.gcsMap = {map: map, mode: () => mode, drawPlan: drawPlan, selectCandidate: selectCandidate};
  document.body.dataset.ready = '1';
})();
