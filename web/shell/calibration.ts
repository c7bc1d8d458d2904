/**
 * The app's WASM thread calibration: at start, the stored result for this machine, browser and ORT build, else a
 * run in the background (throwaway workers, src/worker/thread-calibration.ts) unless both precision and threads
 * are set by hand; re-runnable from Settings. A run never blocks the inference worker: a load made meanwhile uses
 * the rule and says so.
 */
import { dependencies } from '../../package.json';
import {
  loadCalibration,
  runThreadCalibration,
  saveCalibration,
  type CalibrationStorage,
} from '../../src/worker/thread-calibration.ts';
import { calibrationKey, chooseThreads, threadCandidates } from '../../src/worker/thread-choice.ts';
import { errorMessage } from '../../src/common/error-message.ts';
import { wasmThreadCount } from '../../src/worker/backend-select.ts';
import type { AppState, MessageKind, Store } from './state.ts';

export interface CalibrationDeps {
  store: Store<AppState>;
  storage: CalibrationStorage | null;
  createWorker: () => Worker;
  message(kind: MessageKind, topic: string, text: string): void;
  /** Called when a calibration has ended and its result is in the store. */
  onCalibrated?: () => void;
  /** The page's own view: cores, isolation, browser. */
  platform: { cores: number; crossOriginIsolated: boolean; userAgent: string };
}

export interface CalibrationController {
  /** The stored result, or a background run when one is needed. */
  init(): void;
  /** Measures again (Settings → Re-run calibration); ignored while a run is going. */
  rerun(): void;
}

export type Platform = CalibrationDeps['platform'];

const appKey = (p: Platform): string =>
  calibrationKey(p.cores, p.crossOriginIsolated, p.userAgent, dependencies['onnxruntime-web']);

/** The app's fp32 WASM thread count on this platform: the stored calibration's choice, else the rule. */
export function appWasmThreads(storage: CalibrationStorage | null, platform: Platform): number {
  const stored = loadCalibration(storage, appKey(platform));
  return (
    (stored && chooseThreads(stored.timings, 'fp32')) ?? wasmThreadCount(platform.crossOriginIsolated, platform.cores)
  );
}

export function createCalibration(deps: CalibrationDeps): CalibrationController {
  const { store, platform } = deps;
  const key = appKey(platform);
  const setCalibration = (patch: Partial<AppState['calibration']>): void =>
    store.set((s) => ({ calibration: { ...s.calibration, ...patch } }));

  async function run(): Promise<void> {
    if (store.get().calibration.running) return;
    const candidates = threadCandidates(platform.crossOriginIsolated, platform.cores);
    setCalibration({
      running: { done: 0, total: candidates.length, message: 'starting…', timings: [] },
      error: null,
    });
    try {
      const result = await runThreadCalibration({
        candidates,
        key,
        createWorker: deps.createWorker,
        onProgress: (p) => setCalibration({ running: { ...p, timings: [...p.timings] } }),
      });
      saveCalibration(deps.storage, result);
      setCalibration({ result, running: null });
      deps.onCalibrated?.();
      const s = store.get();
      const loaded = s.model.loaded;
      const best = chooseThreads(result.timings, loaded?.dtype === 'q8' ? 'q8' : 'fp32');
      const ran = loaded?.ortWasmThreads ?? loaded?.wasmThreads;
      if (loaded?.backend === 'wasm' && s.settings.wasmThreads === 'auto' && best !== null && best !== ran)
        deps.message(
          'info',
          'calibration',
          `Measured: ${best} WASM thread${best === 1 ? ' is' : 's are'} fastest here; the loaded model runs with ${ran}. ONNX Runtime fixes its threads once it has started: reload the page to use ${best}.`,
        );
    } catch (e) {
      setCalibration({ running: null, error: errorMessage(e) });
      deps.message(
        'warning',
        'calibration',
        `The WASM thread calibration failed (${errorMessage(e)}); the rule is used.`,
      );
    }
  }

  return {
    init() {
      const stored = loadCalibration(deps.storage, key);
      if (stored) setCalibration({ result: stored });
      const { dtype, wasmThreads } = store.get().settings;
      if (!stored && (dtype === 'auto' || wasmThreads === 'auto')) void run();
    },
    rerun() {
      void run();
    },
  };
}
