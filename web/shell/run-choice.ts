/**
 * What a model load asks the worker for, and why, in the words the model card shows: the precision ('auto':
 * fp32 on WebGPU, on WASM by measurement) and the WASM threads ('auto': the calibration's fastest, the rule until
 * it has run). Pure: settings, capabilities and the calibration in, a request patch out.
 */
import { chooseBackend, wasmThreadCount } from '../../src/worker/backend-select.ts';
import type { Capabilities, ChoiceReasons, DtypePreference } from '../../src/worker/protocol.ts';
import {
  chooseThreads,
  defaultWasmDtype,
  type ThreadCalibration,
  type ThreadTiming,
} from '../../src/worker/thread-choice.ts';
import type { Settings } from './settings.ts';

export interface LoadChoice {
  dtype: DtypePreference;
  wasmThreads: number;
  why: Required<ChoiceReasons>;
}

export interface ChoiceInputs {
  settings: Pick<Settings, 'backend' | 'dtype' | 'wasmThreads'>;
  capabilities: Pick<Capabilities, 'webgpu' | 'crossOriginIsolated' | 'hardwareConcurrency'> | null;
  calibration: ThreadCalibration | null;
  calibrating: boolean;
  deviceMemoryGiB: number | null;
}

const ms = (v: number): string => `${v < 10 ? v.toFixed(1) : v.toFixed(0)} ms`;

/** "measured: 1 → 137 ms, 2 → 93 ms" (the times of the precision that runs). */
export function measuredText(timings: readonly ThreadTiming[], dtype: 'fp32' | 'q8'): string {
  const list = [...timings]
    .sort((a, b) => a.threads - b.threads)
    .map((t) => `${t.threads} → ${ms(dtype === 'q8' ? t.q8Ms : t.fp32Ms)}`);
  return `measured: ${list.join(', ')}`;
}

export function loadChoice(i: ChoiceInputs): LoadChoice {
  const { settings, capabilities: caps, calibration } = i;
  const isolated = caps?.crossOriginIsolated ?? false;
  const rule = wasmThreadCount(isolated, caps?.hardwareConcurrency);
  const timings = calibration?.timings ?? [];
  const onWasm = caps?.webgpu ? chooseBackend(caps.webgpu, settings.backend, 'fp32').backend === 'wasm' : true;

  let dtype: DtypePreference;
  let dtypeWhy: string;
  if (settings.dtype !== 'auto') {
    dtype = settings.dtype;
    dtypeWhy = `${settings.dtype === 'q8' ? 'int8' : settings.dtype}: set in Settings`;
  } else if (!onWasm) {
    dtype = 'fp32';
    dtypeWhy = 'fp32 (reference) by default on WebGPU';
  } else {
    const fp32Threads = chooseThreads(timings, 'fp32');
    const q8Threads = chooseThreads(timings, 'q8');
    const at = (n: number | null, key: 'fp32Ms' | 'q8Ms'): number | null =>
      timings.find((t) => t.threads === n)?.[key] ?? null;
    const rule = defaultWasmDtype({
      deviceMemoryGiB: i.deviceMemoryGiB,
      fp32BlockMs: at(fp32Threads, 'fp32Ms'),
      q8BlockMs: at(q8Threads, 'q8Ms'),
    });
    dtype = rule.dtype;
    dtypeWhy = rule.reason + (calibration || !i.calibrating ? '' : ' (the calibration is still running)');
  }

  let wasmThreads: number;
  let threadsWhy: string;
  const measured = chooseThreads(timings, dtype === 'q8' ? 'q8' : 'fp32');
  if (settings.wasmThreads !== 'auto') {
    wasmThreads = isolated ? settings.wasmThreads : 1;
    threadsWhy = isolated ? 'set in Settings' : 'set in Settings, but 1: the page is not cross-origin isolated';
  } else if (measured !== null) {
    wasmThreads = measured;
    threadsWhy = measuredText(timings, dtype === 'q8' ? 'q8' : 'fp32');
  } else {
    wasmThreads = rule;
    threadsWhy = !isolated
      ? 'the page is not cross-origin isolated'
      : i.calibrating
        ? 'rule (every core up to 4) while the calibration runs'
        : 'rule (every core up to 4): not calibrated';
  }
  return { dtype, wasmThreads, why: { threads: threadsWhy, dtype: dtypeWhy } };
}
