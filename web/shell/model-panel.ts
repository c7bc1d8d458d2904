/**
 * The "Model" card: pick Reloc3r-224 / Reloc3r-512 / a local checkpoint, download or load it (progress bar with
 * bytes, %, speed, ETA; cancel), where the weights come from (persisted server URL), backend and precision
 * preferences, and what the weights cache holds (size, remove; fp16 copies `<model>-fp16` are entries of their own).
 */
import { MODEL_CATALOG, MODEL_IDS, isModelId, type ModelId } from '../../src/weights/catalog.ts';
import { copyId, copySourceOf } from '../../src/weights/fp16-cache.ts';
import type { ShellActions } from './actions.ts';
import { formatBytes, formatEta, formatSpeed } from '../ui/format.ts';
import { normalizeServerUrl, type ModelChoice } from './settings.ts';
import type { AppState, Store } from './state.ts';
import { chooseBackend } from '../../src/worker/backend-select.ts';
import type { BackendPreference } from '../../src/worker/protocol.ts';
import type { SyncReadPath } from '../../src/checkpoint/sync-access-source.ts';
import { loadChoice } from './run-choice.ts';
import type { DtypeSetting } from './settings.ts';
import { threadsPanel } from './threads-panel.ts';
import { h, setChildren, setText, show, uniqueId } from '../ui/dom.ts';
import { tokenCachePanel } from './token-cache-panel.ts';

const WEIGHTS_READ_TEXT: Record<SyncReadPath, string> = {
  'sync-access-handle': 'from the OPFS cache through access handles',
  'file-reader-sync': 'with FileReaderSync (no access handle could be opened)',
};

const CHOICE_LABELS: Record<ModelChoice, string> = {
  'Reloc3r-224': 'Reloc3r-224',
  'Reloc3r-512': 'Reloc3r-512',
  local: 'Local checkpoint file',
};

const CHOICE_HINTS: Record<ModelChoice, string> = {
  'Reloc3r-224': '224×224 input, fastest',
  'Reloc3r-512': '512-wide input, most accurate',
  local: 'model.safetensors or .pth (+ config.json)',
};

export function modelPanel(store: Store<AppState>, actions: ShellActions): HTMLElement {
  const radios = new Map<ModelChoice, HTMLInputElement>();
  const choiceName = uniqueId('model-choice');
  const choices = h('div', { class: 'choices' });
  for (const choice of [...MODEL_IDS, 'local'] as ModelChoice[]) {
    const input = h('input', {
      type: 'radio',
      name: choiceName,
      value: choice,
      onchange: () => actions.updateSettings({ modelChoice: choice }),
    });
    radios.set(choice, input);
    choices.append(
      h(
        'label',
        { class: 'choice' },
        input,
        h(
          'span',
          { class: 'choice-text' },
          h('strong', {}, CHOICE_LABELS[choice]),
          h('small', {}, CHOICE_HINTS[choice]),
        ),
      ),
    );
  }

  const loadButton = h(
    'button',
    {
      type: 'button',
      class: 'primary',
      onclick: () => {
        const c = store.get().settings.modelChoice;
        if (isModelId(c)) actions.loadCatalogModel(c);
      },
    },
    'Download',
  );
  const cancelButton = h('button', { type: 'button', onclick: () => actions.cancelModelLoad() }, 'Cancel loading');

  const fileInputId = uniqueId('checkpoint-file');
  const fileInput = h('input', {
    id: fileInputId,
    type: 'file',
    multiple: true,
    accept: '.safetensors,.pth,.pt,.bin,.json',
    class: 'visually-hidden',
    'aria-label': 'Checkpoint file',
    onchange: () => {
      const files = [...(fileInput.files ?? [])];
      fileInput.value = '';
      if (files.length) actions.openLocalCheckpoint(files);
    },
  });
  const fileLabel = h('label', { for: fileInputId, class: 'button primary' }, 'Open checkpoint file…');
  const localRow = h(
    'div',
    { class: 'row' },
    fileInput,
    fileLabel,
    h('small', { class: 'hint' }, 'Pick model.safetensors (or a .pth) together with its config.json'),
  );

  const progress = h('progress', { max: 100, 'aria-label': 'Download progress' });
  const progressText = h('div', { class: 'progress-text mono', 'aria-live': 'polite' });
  const stageText = h('div', { class: 'stage', role: 'status' });
  const progressBox = h('div', { class: 'progress-box' }, stageText, progress, progressText);

  const loadedText = h('div', { class: 'loaded', 'data-testid': 'model-status' });

  // Settings
  const serverInput = h('input', {
    type: 'url',
    spellcheck: 'false',
    autocomplete: 'off',
    onchange: () => {
      const url = normalizeServerUrl(serverInput.value);
      serverInput.setCustomValidity(url ? '' : 'an http(s) URL');
      serverInput.reportValidity();
      if (url) actions.updateSettings({ server: { ...store.get().settings.server, url } });
    },
  });
  const serverId = uniqueId('server');
  serverInput.id = serverId;
  const layoutSelect = h(
    'select',
    {
      onchange: () =>
        actions.updateSettings({
          server: { ...store.get().settings.server, kind: layoutSelect.value === 'folder' ? 'folder' : 'hub' },
        }),
    },
    h('option', { value: 'hub' }, 'Hugging Face layout (/<repo>/resolve/main/)'),
    h('option', { value: 'folder' }, 'Plain folder (files directly under the URL)'),
  );
  const layoutId = uniqueId('server-layout');
  layoutSelect.id = layoutId;
  const backendSelect = h(
    'select',
    {
      onchange: () => actions.updateSettings({ backend: backendSelect.value as BackendPreference }),
    },
    h('option', { value: 'auto' }, 'Auto'),
    h('option', { value: 'webgpu' }, 'WebGPU'),
    h('option', { value: 'wasm' }, 'WASM (CPU)'),
  );
  const backendId = uniqueId('backend');
  backendSelect.id = backendId;
  const dtypeSelect = h(
    'select',
    {
      onchange: () => actions.updateSettings({ dtype: dtypeSelect.value as DtypeSetting }),
    },
    h('option', { value: 'auto' }, 'Auto (measured)'),
    h('option', { value: 'fp32' }, 'fp32 (reference)'),
    h('option', { value: 'fp16' }, 'fp16 (needs shader-f16)'),
    h('option', { value: 'q8' }, 'int8 (faster, smaller, approximate; WASM)'),
  );
  const dtypeId = uniqueId('dtype');
  dtypeSelect.id = dtypeId;
  const capsText = h('p', { class: 'hint', 'data-testid': 'capabilities' });
  const fp16Hint = h('p', { class: 'hint', 'data-testid': 'fp16-hint' });
  const settings = h(
    'details',
    { class: 'settings' },
    h('summary', {}, 'Settings'),
    h('div', { class: 'field' }, h('label', { for: serverId }, 'Model server URL'), serverInput),
    h('div', { class: 'field' }, h('label', { for: layoutId }, 'Server layout'), layoutSelect),
    h(
      'div',
      { class: 'field-row' },
      h('div', { class: 'field' }, h('label', { for: backendId }, 'Backend'), backendSelect),
      h('div', { class: 'field' }, h('label', { for: dtypeId }, 'Precision'), dtypeSelect),
    ),
    fp16Hint,
    threadsPanel(store, actions),
    capsText,
  );

  const cacheList = h('ul', { class: 'cache-list', 'aria-label': 'Cached models' });
  const cacheSummary = h('div', { class: 'hint', 'data-testid': 'cache-size' });
  const cacheBox = h('div', { class: 'cache' }, h('h3', {}, 'Weights cache'), cacheList, cacheSummary);

  const section = h(
    'section',
    { class: 'card', 'aria-labelledby': 'model-heading' },
    h('h2', { id: 'model-heading' }, 'Model'),
    h('fieldset', { class: 'plain' }, h('legend', { class: 'visually-hidden' }, 'Model'), choices),
    h('div', { class: 'row actions' }, loadButton, cancelButton),
    localRow,
    progressBox,
    loadedText,
    settings,
    cacheBox,
    tokenCachePanel(store, actions),
  );

  const render = (s: AppState, prev: AppState | null): void => {
    const { settings: st, model, cache, capabilities } = s;
    for (const [c, r] of radios) r.checked = c === st.modelChoice;
    if (document.activeElement !== serverInput && serverInput.value !== st.server.url)
      serverInput.value = st.server.url;
    layoutSelect.value = st.server.kind;
    backendSelect.value = st.backend;
    dtypeSelect.value = st.dtype;
    const fp16Possible = !!capabilities?.webgpu.shaderF16;
    (dtypeSelect.options[2] as HTMLOptionElement).disabled = !fp16Possible && st.dtype !== 'fp16';

    const choice = st.modelChoice;
    const catalog = isModelId(choice) ? (choice as ModelId) : null;
    show(localRow, choice === 'local');
    const entry = catalog ? cache?.entries.find((e) => e.model === catalog) : undefined;
    // fp16 (WebGPU with shader-f16 only) / q8 (WASM only) load the copy `<model>-fp16` / `<model>-q8`, made once
    // from the fp32 file.
    const run = loadChoice({
      settings: st,
      capabilities,
      calibration: s.calibration.result,
      calibrating: s.calibration.running !== null,
      deviceMemoryGiB: (navigator as { deviceMemory?: number }).deviceMemory ?? null,
    });
    const wanted = run.dtype;
    const loadDtype = capabilities ? chooseBackend(capabilities.webgpu, st.backend, wanted).dtype : 'fp32';
    const fp16Load = loadDtype === 'fp16';
    const copy =
      catalog && loadDtype !== 'fp32' ? cache?.entries.find((e) => e.model === copyId(catalog, loadDtype)) : undefined;
    const loading = model.loading;
    show(loadButton, catalog !== null && loading === null);
    if (catalog) {
      const isLoaded = model.loaded?.model === catalog && model.loaded.source === 'catalog';
      setText(
        loadButton,
        isLoaded
          ? `Reload ${catalog}`
          : entry?.complete || copy?.complete
            ? `Load ${catalog}`
            : entry
              ? `Resume download of ${catalog}`
              : `Download ${catalog} (${formatBytes(MODEL_CATALOG[catalog].approxBytes)})`,
      );
    }
    show(fp16Hint, st.dtype !== 'fp32');
    const auto = st.dtype === 'auto' ? `Auto: ${run.why.dtype}. ` : '';
    setText(
      fp16Hint,
      st.dtype === 'auto' && wanted === 'fp32'
        ? auto
        : auto +
            (wanted === 'q8'
              ? choice === 'local'
                ? 'int8 with a local file uses the file as it is (an int8 file made by the reloc3r CLI runs in int8).'
                : loadDtype === 'q8'
                  ? copy?.complete
                    ? `int8 loads the cached copy ${copy.model}: the Linear layers of the encoder and decoder blocks run with int8 weights (pose deviates slightly from fp32; "Compare with fp32" shows by how much).`
                    : 'int8 converts the model once into an int8 copy in the weights cache (about a quarter of the size), then loads that.'
                  : 'int8 runs on the WASM backend only; this load will use fp32.'
              : choice === 'local'
                ? "fp16 with a local file uses the file's own weights: an fp32 file is cast to fp16 when the model loads (more memory). Open an fp16 file (reloc3r convert-fp16) for half the size."
                : fp16Load
                  ? copy?.complete
                    ? `fp16 loads the cached half-size copy ${copy.model}.`
                    : 'fp16 converts the model once into a half-size copy in the weights cache, then loads that.'
                  : 'fp16 needs WebGPU with shader-f16; this load will use fp32.'),
    );
    loadButton.disabled = loading !== null;
    fileLabel.classList.toggle('disabled', loading !== null);
    fileInput.disabled = loading !== null;
    show(cancelButton, loading !== null);

    show(progressBox, loading !== null);
    if (loading) {
      setText(stageText, loading.queued ? `Waiting for the current job… (${loading.label})` : loading.stageText);
      progress.setAttribute(
        'aria-label',
        loading.stage === 'convert-fp16'
          ? 'fp16 conversion progress'
          : loading.stage === 'convert-q8'
            ? 'int8 conversion progress'
            : 'Download progress',
      );
      const d = loading.download;
      show(progress, d !== null);
      if (d) {
        if (d.percent !== null) {
          progress.value = d.percent;
          progress.setAttribute('aria-valuetext', `${d.percent.toFixed(0)} %`);
        } else {
          progress.removeAttribute('value');
        }
        const total = d.total !== null ? ` of ${formatBytes(d.total)}` : '';
        const pct = d.percent !== null ? ` (${d.percent.toFixed(0)} %)` : '';
        setText(
          progressText,
          `${formatBytes(d.loaded)}${total}${pct} · ${formatSpeed(d.bytesPerSecond)} · ETA ${formatEta(d.etaSeconds)}`,
        );
      } else {
        setText(progressText, '');
      }
    }

    const L = model.loaded;
    loadedText.dataset.ortThreads = String(L?.ortWasmThreads ?? '');
    loadedText.dataset.sharedArrayBuffer = String(L?.sharedArrayBuffer ?? '');
    if (L) {
      // What ran, as ORT itself reported it (the worker's request when ORT said nothing).
      const threads = L.ortWasmThreads ?? L.wasmThreads;
      const threadsWhy = L.why?.threads ? ` (${L.why.threads})` : '';
      const backend =
        L.backend === 'webgpu' ? 'WebGPU' : `WASM · ${threads} thread${threads === 1 ? '' : 's'}${threadsWhy}`;
      const whence =
        L.source === 'catalog'
          ? L.fromCache
            ? 'from the cache'
            : `downloaded ${formatBytes(L.downloadedBytes)}`
          : 'local file';
      setChildren(
        loadedText,
        h('span', { class: 'dot ok', 'aria-hidden': 'true' }),
        h(
          'span',
          {},
          h('strong', {}, L.label),
          ` ready on ${backend}, ${L.dtype} · ${whence} · ${formatBytes(L.weightsBytes)} ${L.weightsFormat}${L.fp16Copy ? ` (fp16 copy ${L.fp16Copy})` : ''}${L.q8Copy ? ` (int8 copy ${L.q8Copy})` : ''}`,
        ),
        h(
          'div',
          { class: 'hint', 'data-testid': 'session-start' },
          `Sessions created in ${(L.sessionMs / 1000).toFixed(1)} s${L.weightsRead ? ` · weights read ${WEIGHTS_READ_TEXT[L.weightsRead]}` : ''}`,
        ),
        L.why?.dtype
          ? h('div', { class: 'hint', 'data-testid': 'precision-reason' }, `Precision: ${L.why.dtype}`)
          : null,
        L.fallbackReason
          ? h('div', { class: 'hint', 'data-testid': 'fallback-reason' }, `Why: ${L.fallbackReason}`)
          : null,
      );
    } else {
      setChildren(
        loadedText,
        h('span', { class: 'dot', 'aria-hidden': 'true' }),
        h('span', { class: 'muted' }, 'No model loaded'),
      );
    }

    if (capabilities && capabilities !== prev?.capabilities) {
      const w = capabilities.webgpu;
      const gpu = w.hasAdapter
        ? `WebGPU adapter: ${w.adapterName}${w.isFallbackAdapter ? ' (software fallback)' : ''}${w.shaderF16 ? ', shader-f16' : ', no shader-f16'}`
        : `WebGPU: ${w.reason}`;
      setText(
        capsText,
        `${gpu}. WASM: ${capabilities.hardwareConcurrency} logical core${capabilities.hardwareConcurrency === 1 ? '' : 's'}, ${capabilities.crossOriginIsolated ? 'cross-origin isolated (threads possible)' : 'page not cross-origin isolated (1 thread)'}.`,
      );
    }

    if (cache !== prev?.cache || loading !== prev?.model.loading) {
      const busyModel = loading?.label;
      setChildren(
        cacheList,
        ...(cache?.entries ?? []).map((e) => {
          const copyOf = copySourceOf(e.model);
          const copyNote = copyOf && isModelId(copyOf.model) ? ` · ${copyOf.kind} copy of ${copyOf.model}` : '';
          return h(
            'li',
            {},
            h(
              'span',
              {},
              h('strong', {}, e.model),
              ` ${formatBytes(e.bytes)}${e.complete ? '' : copyNote ? ' (partial conversion)' : ' (partial download)'}${copyNote}`,
            ),
            h(
              'button',
              {
                type: 'button',
                class: 'small',
                'aria-label': `Remove ${e.model} from the cache`,
                disabled: busyModel !== undefined && (busyModel === e.model || busyModel === copyOf?.model),
                onclick: () => actions.removeCached(e.model),
              },
              'Remove',
            ),
          );
        }),
      );
      if (!cache) setText(cacheSummary, 'Reading the cache…');
      else if (cache.entries.length === 0)
        setText(cacheSummary, 'Nothing cached yet: a downloaded model stays here and works offline.');
      else {
        const total = cache.entries.reduce((a, e) => a + e.bytes, 0);
        const quota = cache.quota ? ` · browser storage quota ${formatBytes(cache.quota)}` : '';
        setText(
          cacheSummary,
          `Total ${formatBytes(total)} in ${cache.kind === 'opfs' ? 'the Origin Private File System' : 'Cache Storage'}${quota}`,
        );
      }
    }
  };
  store.subscribe(render);
  render(store.get(), null);
  return section;
}
