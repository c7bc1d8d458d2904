/**
 * The benchmark page (web/bench.html): measures the app's pipeline stages on this machine's WebGPU (fp32, and
 * fp16 when the adapter has 'shader-f16') and WASM, shows the adapter, a live results table, and exports the
 * figures as JSON. `window.reloc3rBench.run(plan)` runs a plan without the form (what `npm run bench` calls).
 */
import './bench.css';
import { h, setChildren, setText } from '../ui/dom.ts';
import { downloadBlob } from '../ui/download-blob.ts';
import { fetchExamplePair } from '../pair/example-pair.ts';
import { sizeLabel, type BackendBenchRun, type PairRunTimings } from '../../src/bench/stages.ts';
import { adapterInfo, adapterSummary, type AdapterInfo, type GpuForInfo } from './adapter-info.ts';
import { cachedModels, prepareModel, randomModelBytes, type BenchModelChoice } from './models.ts';
import type { BenchConfig, BenchStartTrace } from './protocol.ts';
import {
  BenchCancelled,
  openStepSession,
  runPlan,
  type BenchEnvironment,
  type BenchPageReport,
  type BenchPlan,
  type RunnerEvent,
  type StepSession,
} from './runner.ts';
import { TABLE_COLUMNS, tableRows } from './table.ts';
import { errorMessage } from '../../src/common/error-message.ts';
import { appWasmThreads } from '../shell/calibration.ts';
import { runThreadCalibration } from '../../src/worker/thread-calibration.ts';
import type { ThreadTiming } from '../../src/worker/thread-choice.ts';

/** What a driver (npm run bench, through playwright) calls; handles stand for open StepSessions. */
export interface BenchPageApi {
  environment: BenchEnvironment;
  run(plan: BenchPlan): Promise<BenchPageReport>;
  lastReport: BenchPageReport | null;
  /** Prepares the model and creates one configuration's sessions in a fresh worker. */
  open(
    model: BenchModelChoice,
    config: BenchConfig,
  ): Promise<{ handle: number; sessionCreateMs: number; startTrace: BenchStartTrace | null; modelLabel: string }>;
  pair(handle: number, mode: 224 | 512): Promise<{ timings: PairRunTimings; finite: boolean }>;
  finish(handle: number): Promise<BackendBenchRun>;
  /**
   * The app's thread calibration (calibration.worker.ts: the Linear layers of one ViT-L block, fp32 and int8 timed
   * alternately in one worker) for each thread count: what the int8 kernels alone gain, whatever the rest costs.
   */
  calibrate(threads: readonly number[], runs: number): Promise<ThreadTiming[]>;
}

declare global {
  interface Window {
    reloc3rBench?: BenchPageApi;
  }
}

/** WASM threads the app itself uses in fp32 on this device: its stored calibration's choice, else its rule. */
function appThreads(): number {
  let storage: Storage | null = null;
  try {
    storage = window.localStorage;
  } catch {
    /* storage blocked: the rule */
  }
  return appWasmThreads(storage, {
    cores: navigator.hardwareConcurrency || 1,
    crossOriginIsolated,
    userAgent: navigator.userAgent,
  });
}

export function benchConfigs(
  adapter: AdapterInfo,
  wanted: { wasm: boolean; webgpu32: boolean; webgpu16: boolean },
  threads: number,
): BenchConfig[] {
  const out: BenchConfig[] = [];
  if (wanted.wasm)
    out.push({
      id: `wasm-${threads}t`,
      label: `WASM fp32, ${threads} thread${threads > 1 ? 's' : ''}`,
      backend: 'wasm',
      computeType: 'float32',
      threads,
    });
  if (wanted.webgpu32 && adapter.available)
    out.push({ id: 'webgpu-fp32', label: 'WebGPU fp32', backend: 'webgpu', computeType: 'float32', threads: 1 });
  if (wanted.webgpu16 && adapter.shaderF16)
    out.push({ id: 'webgpu-fp16', label: 'WebGPU fp16', backend: 'webgpu', computeType: 'float16', threads: 1 });
  return out;
}

function downloadReport(report: BenchPageReport): void {
  const name = `reloc3r-bench-${report.createdAt.slice(0, 19).replace(/:/g, '-')}.json`;
  downloadBlob(name, `${JSON.stringify(report, null, 2)}\n`, 'application/json');
}

function limitsTable(limits: Record<string, number>): HTMLElement {
  return h(
    'table',
    { class: 'limits' },
    h(
      'tbody',
      {},
      ...Object.entries(limits).map(([k, v]) => h('tr', {}, h('td', {}, k), h('td', { class: 'mono' }, String(v)))),
    ),
  );
}

function adapterPanel(a: AdapterInfo): HTMLElement {
  if (!a.available) return h('p', { 'data-testid': 'adapter' }, adapterSummary(a));
  const dl = h(
    'dl',
    {},
    h('dt', {}, 'Vendor'),
    h('dd', {}, a.vendor || '–'),
    h('dt', {}, 'Architecture'),
    h('dd', {}, a.architecture || '–'),
    h('dt', {}, 'Device'),
    h('dd', {}, a.device || '–'),
    h('dt', {}, 'Description'),
    h('dd', {}, a.description || '–'),
    h('dt', {}, 'Fallback (software) adapter'),
    h('dd', {}, a.isFallbackAdapter ? 'yes' : 'no'),
    h('dt', {}, 'Subgroup sizes'),
    h('dd', {}, a.subgroupMinSize === null ? 'not reported' : `${a.subgroupMinSize} to ${a.subgroupMaxSize}`),
    h('dt', {}, 'shader-f16'),
    h('dd', {}, a.shaderF16 ? 'yes (fp16 runs)' : 'no (fp16 is skipped)'),
  );
  return h(
    'div',
    { 'data-testid': 'adapter' },
    h('p', {}, adapterSummary(a)),
    dl,
    h(
      'details',
      {},
      h('summary', {}, `Features (${a.features.length})`),
      h('p', { class: 'mono' }, a.features.join(', ')),
    ),
    h('details', {}, h('summary', {}, `Limits (${Object.keys(a.limits).length})`), limitsTable(a.limits)),
  );
}

async function start(root: HTMLElement): Promise<void> {
  const adapter = await adapterInfo((navigator as { gpu?: GpuForInfo }).gpu);
  const environment: BenchEnvironment = {
    userAgent: navigator.userAgent,
    crossOriginIsolated,
    hardwareConcurrency: navigator.hardwareConcurrency || 1,
    deviceMemoryGiB: (navigator as { deviceMemory?: number }).deviceMemory ?? null,
    adapter,
  };
  const params = new URLSearchParams(location.search);
  const urlWeights = params.get('weights');
  const cached = await cachedModels();

  const radio = (value: string, label: string, checked = false): HTMLElement =>
    h('label', { class: 'choice' }, h('input', { type: 'radio', name: 'model', value, checked }), ` ${label}`);
  const check = (name: string, label: string, checked: boolean, disabled = false, note = ''): HTMLElement =>
    h(
      'label',
      { class: 'choice' },
      h('input', { type: 'checkbox', name, checked: checked && !disabled, disabled }),
      ` ${label}`,
      note ? h('small', {}, ` (${note})`) : null,
    );
  const mb = (b: number): string => `${(b / 1e6).toFixed(0)} MB`;
  const threadsSelect = h(
    'select',
    { name: 'threads', 'aria-label': 'WASM threads' },
    ...[1, 2, 4, 8]
      .filter((n) => n === 1 || (crossOriginIsolated && n <= Math.max(2, navigator.hardwareConcurrency || 1)))
      .map((n) => h('option', { value: String(n), selected: n === appThreads() }, String(n))),
  );
  const runsInput = h('input', {
    type: 'number',
    name: 'runs',
    min: '1',
    max: '50',
    value: '3',
    'aria-label': 'Timed runs',
  });
  const warmupInput = h('input', {
    type: 'number',
    name: 'warmup',
    min: '0',
    max: '10',
    value: '1',
    'aria-label': 'Warm-up runs',
  });
  const imagesInput = h('input', {
    type: 'file',
    name: 'images',
    accept: 'image/*',
    multiple: true,
    'aria-label': 'Two images (optional)',
  });
  const form = h(
    'form',
    { class: 'panel' },
    h('h2', {}, 'What to measure'),
    h(
      'fieldset',
      {},
      h('legend', {}, 'Model'),
      radio(
        'random-small',
        `Small random model, golden architecture, generated here (${mb(randomModelBytes('random-small'))}; for a quick check, not full-size speed)`,
        !urlWeights,
      ),
      radio(
        'random-full',
        `Full-size random model, official architecture, generated here (${mb(randomModelBytes('random-full'))}; same speed as the real weights)`,
      ),
      ...cached.map((m) => radio(`cached:${m}`, `${m}, real weights from this app's cache`)),
      urlWeights ? radio('url', `Checkpoint at ${urlWeights}`, true) : null,
    ),
    h(
      'fieldset',
      {},
      h('legend', {}, 'Input size'),
      check('res224', '224x224', true),
      check('res512', '512x384 (landscape)', true),
    ),
    h(
      'fieldset',
      {},
      h('legend', {}, 'Backends'),
      h('span', { class: 'choice' }, check('wasm', 'WASM fp32', true), ' threads ', threadsSelect),
      // A software adapter (SwiftShader) is offered but not preselected: a full-size pair takes many minutes on it.
      check(
        'webgpu32',
        'WebGPU fp32',
        adapter.available && !adapter.isFallbackAdapter,
        !adapter.available,
        !adapter.available ? 'no adapter' : adapter.isFallbackAdapter ? 'software fallback adapter: very slow' : '',
      ),
      check(
        'webgpu16',
        'WebGPU fp16',
        adapter.shaderF16,
        !adapter.shaderF16,
        adapter.shaderF16 ? '' : "adapter lacks 'shader-f16'",
      ),
    ),
    h(
      'fieldset',
      {},
      h('legend', {}, 'Runs'),
      h('label', { class: 'choice' }, 'timed runs ', runsInput),
      h('label', { class: 'choice' }, 'warm-up runs (not counted) ', warmupInput),
      h('label', { class: 'choice' }, 'images ', imagesInput, h('small', {}, ' (default: the example TUM pair)')),
    ),
  );
  const runButton = h('button', { type: 'button', class: 'primary' }, 'Run benchmark');
  const cancelButton = h('button', { type: 'button', disabled: true }, 'Cancel');
  const exportButton = h('button', { type: 'button', disabled: true, 'data-testid': 'bench-export' }, 'Export JSON');
  const status = h(
    'p',
    { 'data-testid': 'bench-status', 'data-state': 'idle', 'aria-live': 'polite', class: 'status' },
    'Ready.',
  );
  const tbody = h('tbody', {});
  const table = h(
    'table',
    { 'data-testid': 'bench-table', class: 'results' },
    h('thead', {}, h('tr', {}, ...TABLE_COLUMNS.map((c) => h('th', {}, c)))),
    tbody,
  );
  const modelNote = h('p', { class: 'hint', 'data-testid': 'bench-model' }, '');
  setChildren(
    root,
    h('header', { class: 'bench-top' }, h('h1', {}, 'Reloc3r benchmark'), h('a', { href: './' }, 'back to the app')),
    h(
      'section',
      { class: 'panel' },
      h('h2', {}, 'This machine'),
      h('p', {}, `${navigator.userAgent}`),
      h(
        'p',
        {},
        `Logical cores: ${environment.hardwareConcurrency} · cross-origin isolated (WASM threads): ${crossOriginIsolated ? 'yes' : 'no'}`,
      ),
      h('h3', {}, 'WebGPU adapter'),
      adapterPanel(adapter),
    ),
    form,
    h(
      'section',
      { class: 'panel' },
      h('div', { class: 'buttons' }, runButton, cancelButton, exportButton),
      status,
      h(
        'p',
        { class: 'hint' },
        "Medians over the timed runs. Preprocess = decode + resize of one image; encoder per image; decoder + head per pair; SVD + motion avg. = both heads' 3x3 SVDs plus one two-view motion averaging; whole pair = all of it end to end.",
      ),
      modelNote,
      h('div', { class: 'table-scroll' }, table),
    ),
  );

  let report: BenchPageReport | null = null;
  /** The configuration running now: its finished resolutions, and a line for its last run. */
  let partial: BackendBenchRun | null = null;
  const live = new Map<string, HTMLElement>();
  const render = (): void => {
    const runs = [...(report?.runs ?? []), ...(partial ? [partial] : [])];
    setChildren(
      tbody,
      ...tableRows(runs).map((r) =>
        h(
          'tr',
          { 'data-row': r.id },
          ...r.cells.map((c) => h('td', {}, c)),
          r.error ? h('td', { class: 'error' }, r.error) : null,
        ),
      ),
      ...live.values(),
    );
  };
  const setState = (state: string, text: string): void => {
    status.dataset.state = state;
    setText(status, text);
  };
  const onEvent = (e: RunnerEvent): void => {
    // '[bench]' lines let a driver (npm run bench, through playwright) follow the progress.
    if (e.type === 'status') console.info(`[bench] ${e.message}`);
    else if (e.type === 'progress' && e.progress.stage === 'done' && e.progress.timings) {
      console.info(
        `[bench] ${e.config.label}, ${e.mode}: run ${e.progress.run}/${e.progress.of}${e.progress.warmup ? ' (warm-up)' : ''}: pair ${Math.round(e.progress.timings.pairMs)} ms`,
      );
    }
    if (e.type === 'status') setState('running', e.message);
    else if (e.type === 'progress') {
      const p = e.progress;
      setState(
        'running',
        `${e.config.label}, ${e.mode}: run ${p.run}/${p.of}${p.warmup ? ' (warm-up)' : ''}: ${p.stage}`,
      );
      if (p.stage === 'done' && p.timings) {
        const t = p.timings;
        live.set(
          e.config.id,
          h(
            'tr',
            { class: 'live' },
            h('td', {}, e.config.label),
            h('td', {}, sizeLabel(t.inputShape)),
            h(
              'td',
              { colSpan: 8 },
              `last run: pair ${Math.round(t.pairMs)} ms (encoder ${Math.round(t.encoderMs[0])} + ${Math.round(t.encoderMs[1])} ms, decoder ${Math.round(t.decoderHeadMs)} ms)`,
            ),
          ),
        );
        render();
      }
    } else if (e.type === 'partial') {
      partial = e.run;
      live.clear();
      render();
    } else {
      live.clear();
      partial = null;
      report = e.report;
      render();
    }
  };

  let controller: AbortController | null = null;
  const run = async (plan: BenchPlan): Promise<BenchPageReport> => {
    controller = new AbortController();
    runButton.disabled = true;
    cancelButton.disabled = false;
    exportButton.disabled = true;
    report = null;
    partial = null;
    live.clear();
    render();
    try {
      const r = await runPlan(plan, { environment, onEvent, signal: controller.signal });
      report = r;
      api.lastReport = r;
      setText(
        modelNote,
        `Model: ${r.model.label}, ${(r.model.weightsBytes / 1e6).toFixed(0)} MB. Images: ${r.images}.`,
      );
      const failed = r.runs.filter((x) => x.error).length;
      setState(
        failed ? 'error' : 'done',
        failed
          ? `Done, ${failed} configuration(s) failed (see the table).`
          : `Done: ${r.runs.length} configuration(s).`,
      );
      return r;
    } catch (e) {
      const cancelled = e instanceof BenchCancelled;
      if (report) {
        report.error = cancelled ? 'cancelled' : errorMessage(e);
        api.lastReport = report;
      }
      setState(cancelled ? 'cancelled' : 'error', cancelled ? 'Cancelled.' : `Failed: ${errorMessage(e)}`);
      throw e;
    } finally {
      live.clear();
      partial = null;
      render();
      controller = null;
      runButton.disabled = false;
      cancelButton.disabled = true;
      exportButton.disabled = report === null;
    }
  };
  const sessions = new Map<number, StepSession>();
  let nextHandle = 1;
  const session = (handle: number): StepSession => {
    const s = sessions.get(handle);
    if (!s) throw new Error(`no open benchmark session ${handle}`);
    return s;
  };
  const api: BenchPageApi = {
    environment,
    run,
    lastReport: null,
    async open(choice, config) {
      const model = await prepareModel(choice, (message) => console.info(`[bench] ${message}`));
      const s = await openStepSession(model, config, await fetchExamplePair(), { onEvent });
      const handle = nextHandle++;
      sessions.set(handle, s);
      return { handle, sessionCreateMs: s.sessionCreateMs, startTrace: s.startTrace, modelLabel: model.label };
    },
    pair: async (handle, mode) => session(handle).pair(mode),
    async finish(handle) {
      const run = await session(handle).finish();
      sessions.delete(handle);
      return run;
    },
    async calibrate(threads, runs) {
      const calibration = await runThreadCalibration({
        candidates: threads,
        key: 'bench',
        runs,
        createWorker: () =>
          new Worker(new URL('../../src/worker/calibration.worker.ts', import.meta.url), {
            type: 'module',
            name: 'reloc3r-calibration',
          }),
        onProgress: (p) => console.info(`[bench] calibration: ${p.message}`),
      });
      return calibration.timings;
    },
  };
  window.reloc3rBench = api;

  const planFromForm = (): BenchPlan => {
    const data = new FormData(form);
    const m = String(data.get('model') ?? 'random-small');
    const model: BenchModelChoice =
      m === 'url' && urlWeights
        ? { kind: 'url', url: urlWeights, configUrl: params.get('config') }
        : m.startsWith('cached:')
          ? { kind: 'cached', model: m.slice(7) as (typeof cached)[number] }
          : m === 'random-full'
            ? { kind: 'random-full' }
            : { kind: 'random-small' };
    const modes = [data.has('res224') ? 224 : null, data.has('res512') ? 512 : null].filter(
      (x): x is 224 | 512 => x !== null,
    );
    const configs = benchConfigs(
      adapter,
      { wasm: data.has('wasm'), webgpu32: data.has('webgpu32'), webgpu16: data.has('webgpu16') },
      Number(threadsSelect.value),
    );
    const files = imagesInput.files ? [...imagesInput.files] : [];
    if (files.length !== 0 && files.length !== 2)
      throw new Error('choose exactly two images (or none for the example pair)');
    return {
      model,
      modes,
      configs,
      runs: Math.max(1, Math.round(Number(runsInput.value) || 3)),
      warmup: Math.max(0, Math.round(Number(warmupInput.value) || 0)),
      images: files.length === 2 ? [files[0], files[1]] : undefined,
      imageLabel: files.length === 2 ? `${files[0].name}, ${files[1].name}` : undefined,
    };
  };
  runButton.addEventListener('click', () => {
    let plan: BenchPlan;
    try {
      plan = planFromForm();
      if (plan.modes.length === 0 || plan.configs.length === 0)
        throw new Error('pick at least one input size and one backend');
    } catch (e) {
      setState('error', errorMessage(e));
      return;
    }
    run(plan).catch(() => undefined);
  });
  cancelButton.addEventListener('click', () => controller?.abort());
  exportButton.addEventListener('click', () => {
    if (report) downloadReport(report);
  });
  root.dataset.ready = 'true';
}

const root = document.getElementById('bench');
if (root) {
  start(root).catch((e: unknown) => {
    root.textContent = `The benchmark page failed to start: ${errorMessage(e)}`;
  });
}
