/**
 * The map mode's layout: sidebar (the shared model card is placed first by the app, then Database, Queries and
 * Localize), main column (the shared messages, the map card with the 3D view, the Explain card of the selected
 * query, the results table and exports). Renders from the store only; the 3D view, the explanation and the table
 * are redrawn from results, never by re-running. A query is selected by clicking or tapping its frustum or its
 * row; the arrow keys step through the rows.
 */
import './map-mode.css';
import { translationOf } from '../../src/geometry/mat4.ts';
import { rotationAngleDeg } from '../../src/geometry/metrics.ts';
import { vislocColmap, vislocPosesJson, vislocTum } from '../../src/pipeline/visloc-export.ts';
import { HIGHLIGHT_COLOR, MAP_COLORS, MapScene } from '../../src/viewer/index.ts';
import { motionOverlayData, type ViewsExplanation } from '../motion-explain/view-explanation.ts';
import type { AppState, Store } from '../shell/state.ts';
import { h, setChildren, setText, show, uniqueId } from '../ui/dom.ts';
import { downloadBlob } from '../ui/download-blob.ts';
import { dropZone as fileDropZone } from '../ui/drop-zone.ts';
import { formatDuration } from '../ui/format.ts';
import { modeLayout, type ModeLayout } from '../ui/mode-layout.ts';
import { resolutionPicker } from '../ui/resolution-picker.ts';
import { legendItem } from '../ui/scene-stage.ts';
import { zipStore } from '../video/export/zip-store.ts';
import type { LocalizedQueryData } from '../../src/worker/protocol.ts';
import type { MapModeController } from './controller.ts';
import { mapExplainCard } from './explain/explain-card.ts';
import { explainQuery } from './explain/query-explanation.ts';
import { folderFromDrop, folderFromPicked } from './folder-files.ts';
import { steppedQuery, type MapModeState } from './state.ts';
import { tokenCacheLine } from './token-cache-line.ts';

function dropZone(label: string, testid: string, input: HTMLInputElement, onDrop: (e: DragEvent) => void): HTMLElement {
  const zone = h(
    'div',
    { class: 'drop map-drop', 'data-testid': testid },
    input,
    h('label', { for: input.id, class: 'drop-label wide' }, h('span', { class: 'placeholder' }, label)),
  );
  zone.addEventListener('dragover', (e) => {
    e.preventDefault();
    zone.classList.add('over');
  });
  zone.addEventListener('dragleave', () => zone.classList.remove('over'));
  zone.addEventListener('drop', (e) => {
    e.preventDefault();
    zone.classList.remove('over');
    onDrop(e);
  });
  return zone;
}

function doneResults(s: MapModeState): LocalizedQueryData[] {
  return s.results.filter((r): r is LocalizedQueryData => r !== null);
}

export function mapModeView(controller: MapModeController, app: Store<AppState>): ModeLayout {
  const { store, actions } = controller;

  // Database
  const dbInput = h('input', {
    id: uniqueId('map-db'),
    type: 'file',
    multiple: true,
    class: 'visually-hidden',
    'aria-label': 'Database folder',
    onchange: () => {
      const files = [...(dbInput.files ?? [])];
      dbInput.value = '';
      if (files.length) actions.openDatabase(folderFromPicked(files));
    },
  });
  dbInput.setAttribute('webkitdirectory', '');
  const dbInfo = h('p', { class: 'hint', 'data-testid': 'map-db-info' }, 'No database yet.');
  const dbCard = h(
    'section',
    { class: 'card', 'aria-labelledby': 'map-db-heading' },
    h('h2', { id: 'map-db-heading' }, 'Posed database'),
    dropZone(
      'Drop a database folder, or click to choose: a COLMAP model (text or .bin) with its images, a poses JSON export, a TUM groundtruth.txt, a gt.json, a 7 Scenes or Cambridge scene',
      'map-db-drop',
      dbInput,
      (e) => {
        if (e.dataTransfer?.items.length) actions.openDatabase(folderFromDrop(e.dataTransfer.items));
      },
    ),
    dbInfo,
  );

  // Queries
  const qDrop = fileDropZone({
    inputLabel: 'Query photos',
    idPrefix: 'map-queries',
    accept: 'image/*',
    className: 'map-drop',
    labelClassName: 'wide',
    testId: 'map-queries-drop',
    content: [
      h('span', { class: 'placeholder' }, 'Drop query photos, or click to choose (JPEG, PNG, WebP, AVIF, GIF)'),
    ],
    onFiles: (files) => actions.openQueries(files),
  });
  const qInfo = h('p', { class: 'hint', 'data-testid': 'map-queries-info' }, 'No query photos yet.');
  const qCard = h(
    'section',
    { class: 'card', 'aria-labelledby': 'map-q-heading' },
    h('h2', { id: 'map-q-heading' }, 'Queries'),
    qDrop.root,
    qInfo,
  );

  // Localize
  const rName = uniqueId('map-retrieval');
  const tokensRadio = h('input', {
    type: 'radio',
    name: rName,
    value: 'tokens',
    onchange: () => actions.setRetrieval('tokens'),
  });
  const allRadio = h('input', {
    type: 'radio',
    name: rName,
    value: 'all',
    onchange: () => actions.setRetrieval('all'),
  });
  const topInput = h('input', {
    type: 'number',
    min: '1',
    step: '1',
    class: 'num',
    'aria-label': 'K (database images per query)',
    oninput: () => actions.setTop(topInput.value),
  });
  const robust = h('input', { type: 'checkbox', onchange: () => actions.setRobust(robust.checked) });
  const resolution = resolutionPicker((r) => actions.setResolution(r));
  const runButton = h('button', { type: 'button', class: 'primary', onclick: () => actions.run() }, 'Localize queries');
  const cancelButton = h('button', { type: 'button', onclick: () => actions.cancel() }, 'Cancel');
  const status = h('p', { class: 'status', role: 'status', 'data-testid': 'map-status' });
  const tokenCacheText = h('p', { class: 'hint', 'data-testid': 'map-token-cache' });
  const locCard = h(
    'section',
    { class: 'card', 'aria-labelledby': 'map-loc-heading' },
    h('h2', { id: 'map-loc-heading' }, 'Localize'),
    h(
      'fieldset',
      { class: 'plain' },
      h('legend', {}, 'Retrieval (which database images each query is compared with)'),
      h(
        'label',
        {},
        tokensRadio,
        ' Built-in: the top K by encoder-token similarity (ours, not the paper’s NetVLAD) — K ',
        topInput,
      ),
      h('label', {}, allRadio, ' All database images'),
    ),
    h('label', {}, robust, ' Robust averaging (inlier selection over the K, exhaustive RANSAC)'),
    resolution.element,
    h('div', { class: 'actions' }, runButton, cancelButton),
    status,
    tokenCacheText,
  );

  // Map card
  const canvas = h('canvas', {
    class: 'scene-canvas',
    role: 'img',
    'aria-label': '3D map: database cameras and localized queries',
    'data-testid': 'map-scene',
    tabindex: '0',
  });
  const failure = h('div', { class: 'scene-empty', hidden: true });
  const stage = h('div', { class: 'scene-wrap' }, canvas, failure);
  const scaleId = uniqueId('map-frustum');
  const scaleInput = h('input', {
    id: scaleId,
    type: 'range',
    min: '0.02',
    max: '1',
    step: '0.01',
    oninput: () => actions.setFrustumScale(Number(scaleInput.value)),
  });
  const resetButton = h('button', { type: 'button', class: 'small', onclick: () => scene?.resetView() }, 'Reset view');
  const legend = h(
    'div',
    { class: 'legend' },
    legendItem(MAP_COLORS.database, 'Database camera (given pose)'),
    legendItem(MAP_COLORS.query, 'Localized query'),
    legendItem(MAP_COLORS.degenerate, 'Degenerate (position unreliable)'),
    legendItem(MAP_COLORS.link, 'Database images a query used'),
    legendItem(HIGHLIGHT_COLOR, 'Selected query (its rays: Explain, below)'),
  );

  const mapCard = h(
    'section',
    { class: 'card viewer', 'aria-labelledby': 'map-heading' },
    h(
      'div',
      { class: 'card-head' },
      h('h2', { id: 'map-heading' }, 'Map'),
      h('div', { class: 'toolbar' }, h('label', { for: scaleId }, 'Map camera size'), scaleInput, resetButton),
    ),
    h(
      'p',
      { class: 'hint' },
      'World = the database’s own frame and units (OpenCV camera axes). Drag to orbit, scroll to zoom, right-drag to pan; arrow keys and +/− when the view has focus. Click or tap a query’s camera to explain it.',
    ),
    stage,
    legend,
  );

  const explain = mapExplainCard(actions);

  // Results
  const table = h('table', {
    class: 'results',
    'data-testid': 'map-results',
    onkeydown: (e: Event) => stepWithKeys(e as KeyboardEvent),
  });
  const summary = h('p', { class: 'hint', 'data-testid': 'map-summary' });
  const exportJson = h('button', { type: 'button', class: 'small', onclick: () => exportAs('json') }, 'Export JSON');
  const exportTum = h('button', { type: 'button', class: 'small', onclick: () => exportAs('tum') }, 'Export TUM');
  const exportColmap = h(
    'button',
    { type: 'button', class: 'small', onclick: () => exportAs('colmap') },
    'Export COLMAP',
  );
  const resultsCard = h(
    'section',
    { class: 'card', 'aria-labelledby': 'map-results-heading' },
    h(
      'div',
      { class: 'card-head' },
      h('h2', { id: 'map-results-heading' }, 'Localized queries'),
      h('div', { class: 'toolbar' }, exportJson, exportTum, exportColmap),
    ),
    summary,
    h('div', { class: 'table-wrap' }, table),
  );

  function exportAs(kind: 'json' | 'tum' | 'colmap'): void {
    const s = store.get();
    if (!s.resultsFor) return;
    const rows = doneResults(s);
    const stem = `visloc-${s.resultsFor.database.name}`.replace(/[^\w.-]+/g, '_');
    if (kind === 'json')
      downloadBlob(`${stem}.json`, vislocPosesJson(s.resultsFor.database.images, rows), 'application/json');
    else if (kind === 'tum') downloadBlob(`${stem}.txt`, vislocTum(rows, s.resultsFor.database.name), 'text/plain');
    else {
      const q = s.resultsFor.queries;
      const t = vislocColmap(rows, (r) => [q[r.index].width, q[r.index].height]);
      const zip = zipStore([
        { name: `${stem}_colmap/cameras.txt`, data: t.camerasTxt },
        { name: `${stem}_colmap/images.txt`, data: t.imagesTxt },
        { name: `${stem}_colmap/points3D.txt`, data: t.points3DTxt },
      ]);
      downloadBlob(`${stem}_colmap.zip`, zip as Uint8Array<ArrayBuffer>, 'application/zip');
    }
  }

  let scene: MapScene | null = null;
  try {
    scene = new MapScene(canvas, { frustumScale: store.get().frustumScale, onSelect: (i) => actions.select(i) });
  } catch (e) {
    show(canvas, false);
    show(failure, true);
    setText(
      failure,
      `The 3D view is unavailable here (WebGL2 could not start: ${e instanceof Error ? e.message : String(e)}). Poses and exports still work.`,
    );
  }
  canvas.dataset.database = '0';
  canvas.dataset.queries = '0';

  const fmt = (x: number) => (Math.abs(x) >= 100 ? x.toFixed(1) : x.toFixed(3));
  let rowButtons: (HTMLButtonElement | null)[] = [];
  function stepWithKeys(e: KeyboardEvent): void {
    const step = e.key === 'ArrowDown' ? 1 : e.key === 'ArrowUp' ? -1 : 0;
    if (!step) return;
    e.preventDefault();
    const s = store.get();
    const next = steppedQuery(s.results, s.selected, step);
    if (next === null) return;
    actions.select(next);
    rowButtons[next]?.focus();
  }
  function renderSelection(s: MapModeState): void {
    rowButtons.forEach((b, i) => {
      b?.setAttribute('aria-pressed', String(s.selected === i));
      b?.closest('tr')?.classList.toggle('selected', s.selected === i);
    });
  }
  function renderTable(s: MapModeState): void {
    const head = h(
      'tr',
      {},
      ...[
        'Query (select to explain)',
        'Centre x, y, z (database world)',
        'Rotation vs world (°)',
        'Database images used',
        'Degenerate',
        'Conditioning (s_min/s_max)',
        'Time',
      ].map((t) => h('th', { scope: 'col' }, t)),
    );
    rowButtons = s.results.map(() => null);
    const rows = s.results.map((r, i) => {
      const name = s.resultsFor?.queries[i]?.name ?? '';
      if (!r)
        return h(
          'tr',
          {},
          h('td', {}, name),
          h('td', { colspan: '6', class: 'hint' }, s.run ? 'waiting…' : 'not localized'),
        );
      const used = r.retrieved
        .map(
          (d, k) =>
            `${d.name}${d.score === null ? '' : ` (${d.score.toFixed(3)})`}${r.inliers && !r.inliers.includes(k) ? ' [outlier]' : ''}`,
        )
        .join(', ');
      const button = h(
        'button',
        {
          type: 'button',
          class: 'row-select',
          'aria-pressed': 'false',
          'aria-label': `Explain query ${r.name}`,
          onclick: () => actions.select(i),
        },
        r.name,
      );
      rowButtons[i] = button;
      return h(
        'tr',
        { 'data-testid': 'map-result-row', 'data-index': String(i), onclick: () => actions.select(i) },
        h('td', {}, button),
        h('td', { class: 'mono' }, translationOf(r.camToWorld).map(fmt).join(', ')),
        h('td', { class: 'mono' }, rotationAngleDeg(r.camToWorld).toFixed(2)),
        h('td', {}, used),
        h('td', {}, r.degenerate ? 'yes (near-parallel rays)' : 'no'),
        h('td', { class: 'mono' }, r.conditioning.toFixed(4)),
        h('td', { class: 'mono' }, formatDuration(r.timingsMs.total)),
      );
    });
    setChildren(table, h('thead', {}, head), h('tbody', {}, ...rows));
    renderSelection(s);
  }

  // The selected query's explanation, computed once per selection and results, shared by the card and the scene.
  let explainedFor: unknown[] = [];
  let explained: ViewsExplanation | null = null;
  function explanationOf(s: MapModeState): ViewsExplanation | null {
    if (explainedFor[0] !== s.results || explainedFor[1] !== s.selected) {
      const r = s.selected === null ? null : (s.results[s.selected] ?? null);
      explained = r && s.resultsFor ? explainQuery(r, s.resultsFor.database.images) : null;
      explainedFor = [s.results, s.selected];
    }
    return explained;
  }
  let overlayFor: unknown[] = [];

  let drawnDb: MapModeState['database'] | undefined;
  let drawnResults: MapModeState['results'] | undefined;
  let drawnScale = store.get().frustumScale;
  let tableFor: unknown[] | undefined;
  function render(s: MapModeState): void {
    const db = s.database;
    setText(dbInfo, db ? `${db.name}: ${db.format}, ${db.images.length} posed images` : 'No database yet.');
    setText(
      qInfo,
      s.queries.length
        ? `${s.queries.length} photo${s.queries.length > 1 ? 's' : ''}: ${s.queries.map((q) => `${q.name} (${q.width}×${q.height})`).join(', ')}`
        : 'No query photos yet.',
    );
    tokensRadio.checked = s.retrieval === 'tokens';
    allRadio.checked = s.retrieval === 'all';
    if (document.activeElement !== topInput) topInput.value = s.top;
    topInput.disabled = s.retrieval !== 'tokens';
    robust.checked = s.robust;
    resolution.render(app.get().settings.resolution, s.run !== null);
    scaleInput.value = String(s.frustumScale);
    const busy = s.run !== null || s.loading !== null;
    runButton.disabled = busy || !db || s.queries.length === 0 || (!app.get().model.loaded && !app.get().model.loading);
    cancelButton.disabled = s.run === null || s.run.status === 'cancelling';
    const o = s.outcome;
    setText(
      status,
      s.loading ??
        (s.run
          ? `${s.run.stageText} — ${s.run.done} of ${s.run.total} queries`
          : o
            ? o.status === 'done'
              ? `Done: ${o.summary?.queries ?? 0} queries in ${formatDuration(o.summary?.elapsedMs ?? 0)} (${o.summary?.backend ?? ''}, ${o.summary?.resolution ?? ''}; ${o.summary?.databaseEncoded ?? 0} database images encoded)`
              : o.status === 'cancelled'
                ? `Cancelled after ${doneResults(s).length} queries.`
                : 'Failed (see the message above).'
            : ''),
    );
    setText(tokenCacheText, o?.summary ? tokenCacheLine(o.summary) : '');
    const any = doneResults(s).length > 0;
    for (const b of [exportJson, exportTum, exportColmap]) b.disabled = !any || s.run !== null;
    if (scene) {
      const shownDb = s.resultsFor?.database ?? db;
      if (shownDb !== drawnDb) {
        scene.setDatabase(shownDb ? shownDb.images.map((im) => im.camToWorld) : []);
        drawnDb = shownDb;
        drawnResults = undefined;
        overlayFor = [];
      }
      if (s.results !== drawnResults) {
        scene.clearQueries();
        const thumbs = controller.thumbnails();
        for (const r of doneResults(s)) {
          const q = s.resultsFor?.queries[r.index];
          scene.addQuery({
            index: r.index,
            camToWorld: r.camToWorld,
            database: r.retrieved.map((d) => d.index),
            degenerate: r.degenerate,
            image: thumbs[r.index] ?? null,
            aspect: q ? q.width / q.height : undefined,
          });
        }
        drawnResults = s.results;
        overlayFor = []; // clearQueries removed the selection and the overlay
      }
      if (s.frustumScale !== drawnScale) {
        scene.setFrustumScale(s.frustumScale);
        drawnScale = s.frustumScale;
      }
      if (scene.selectedIndex !== s.selected) scene.selectQuery(s.selected);
      const e = explanationOf(s);
      const key = [e, s.showRays, s.frustumScale];
      if (key.some((k, i) => k !== overlayFor[i])) {
        scene.setMotionOverlay(e && s.showRays ? motionOverlayData(e, s.frustumScale) : null);
        overlayFor = key;
        canvas.dataset.rays = String(scene.motionOverlay?.drawnRays.length ?? 0);
      }
      canvas.dataset.database = String(scene.databaseCount);
      canvas.dataset.queries = String(scene.queryCount);
    }
    setText(
      summary,
      s.resultsFor
        ? `${doneResults(s).length} of ${s.resultsFor.queries.length} queries localized against ${s.resultsFor.database.images.length} database images; scores are descriptor cosine similarities (built-in retrieval).`
        : 'Results appear here as each query is localized.',
    );
    // The table only changes with the results or the run state (waiting / not localized).
    if (tableFor?.[0] !== s.results || tableFor[1] !== (s.run === null)) {
      renderTable(s);
      tableFor = [s.results, s.run === null];
    } else renderSelection(s);
    explain.render(s, explanationOf(s));
  }
  store.subscribe(render);
  app.subscribe(() => render(store.get()));
  render(store.get());

  return modeLayout([dbCard, qCard, locCard], [mapCard, explain.element, resultsCard]);
}
