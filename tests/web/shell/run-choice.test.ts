/**
 * web/shell/run-choice.ts: what a load asks for (precision, WASM threads) and the reasons the model card shows,
 * from settings, capabilities and a fabricated calibration.
 */
import { describe, expect, it } from 'vitest';
import { loadChoice, measuredText } from '../../../web/shell/run-choice.ts';
import { DEFAULT_SETTINGS } from '../../../web/shell/settings.ts';
import type { Capabilities, WebGpuCapability } from '../../../src/worker/protocol.ts';
import type { ThreadCalibration } from '../../../src/worker/thread-choice.ts';

const noGpu: WebGpuCapability = {
  available: false,
  reason: 'no WebGPU',
  hasAdapter: false,
  isFallbackAdapter: false,
  shaderF16: false,
  adapterName: null,
};
const caps = (patch: Partial<Capabilities> = {}): Capabilities => ({
  webgpu: noGpu,
  crossOriginIsolated: true,
  wasmThreads: 2,
  hardwareConcurrency: 2,
  ...patch,
});
const calibration: ThreadCalibration = {
  key: 'k',
  timings: [
    { threads: 1, fp32Ms: 137, q8Ms: 60, ortThreads: 1 },
    { threads: 2, fp32Ms: 93, q8Ms: 58, ortThreads: 2 },
  ],
  costMs: 6000,
  measuredAt: '2026-12-16',
};
const base = { settings: DEFAULT_SETTINGS, capabilities: caps(), calibration, calibrating: false, deviceMemoryGiB: 8 };

describe('loadChoice', () => {
  it('auto on WASM: the measured fastest threads for the precision chosen by the rule, both with reasons', () => {
    expect(loadChoice(base)).toEqual({
      dtype: 'fp32',
      wasmThreads: 2,
      why: {
        threads: 'measured: 1 → 137 ms, 2 → 93 ms',
        dtype: expect.stringMatching(/^fp32 \(reference\) by default: measured, an fp32 224 pair takes about 6 s/),
      },
    });
    // int8 where memory is short; its own timings pick its threads (58 vs 60 ms: within 10%, so 1)
    expect(loadChoice({ ...base, deviceMemoryGiB: 4 })).toMatchObject({
      dtype: 'q8',
      wasmThreads: 1,
      why: { threads: 'measured: 1 → 60 ms, 2 → 58 ms' },
    });
  });

  it('before the calibration ends: the rule, and says so', () => {
    expect(loadChoice({ ...base, calibration: null, calibrating: true })).toEqual({
      dtype: 'fp32',
      wasmThreads: 2,
      why: {
        threads: 'rule (every core up to 4) while the calibration runs',
        dtype: 'fp32 (reference) by default: no calibration yet (the calibration is still running)',
      },
    });
  });

  it('manual settings win; threads are 1 without cross-origin isolation', () => {
    const settings = { ...DEFAULT_SETTINGS, dtype: 'q8' as const, wasmThreads: 1 };
    expect(loadChoice({ ...base, settings })).toEqual({
      dtype: 'q8',
      wasmThreads: 1,
      why: { threads: 'set in Settings', dtype: 'int8: set in Settings' },
    });
    const notIsolated = loadChoice({
      ...base,
      settings: { ...settings, wasmThreads: 4 },
      capabilities: caps({ crossOriginIsolated: false }),
    });
    expect(notIsolated.wasmThreads).toBe(1);
    expect(notIsolated.why.threads).toContain('not cross-origin isolated');
  });

  it('auto precision on WebGPU is fp32', () => {
    const gpu = caps({ webgpu: { ...noGpu, available: true, reason: null, hasAdapter: true } });
    expect(loadChoice({ ...base, capabilities: gpu, deviceMemoryGiB: 2 })).toMatchObject({
      dtype: 'fp32',
      why: { dtype: 'fp32 (reference) by default on WebGPU' },
    });
  });
});

describe('measuredText', () => {
  it('lists the thread counts in order with the times of one precision', () => {
    expect(measuredText([...calibration.timings].reverse(), 'q8')).toBe('measured: 1 → 60 ms, 2 → 58 ms');
  });
});
