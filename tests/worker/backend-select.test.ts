import { describe, expect, it } from 'vitest';
import {
  chooseBackend,
  probeWebGpu,
  wasmThreadCount,
  type AdapterLike,
  type GpuLike,
} from '../../src/worker/backend-select.ts';

const adapter = (opts: { fallback?: boolean; f16?: boolean; legacyFlag?: boolean } = {}): AdapterLike => ({
  features: new Set(opts.f16 ? ['shader-f16', 'timestamp-query'] : ['timestamp-query']),
  info: opts.legacyFlag
    ? { vendor: 'acme', architecture: 'rdna3' }
    : {
        vendor: opts.fallback ? 'google' : 'acme',
        architecture: opts.fallback ? 'swiftshader' : 'rdna3',
        isFallbackAdapter: !!opts.fallback,
      },
  isFallbackAdapter: opts.legacyFlag ? !!opts.fallback : undefined,
});
const gpu = (a: AdapterLike | null | Error): GpuLike => ({
  requestAdapter: async () => {
    if (a instanceof Error) throw a;
    return a;
  },
});

describe('probeWebGpu', () => {
  it('says why WebGPU is unavailable: no navigator.gpu, no adapter, a failed request', async () => {
    expect((await probeWebGpu(undefined)).capability).toMatchObject({
      available: false,
      hasAdapter: false,
      reason: expect.stringContaining('navigator.gpu is missing'),
    });
    expect((await probeWebGpu(gpu(null))).capability).toMatchObject({
      available: false,
      hasAdapter: false,
      reason: expect.stringContaining('no WebGPU adapter'),
    });
    expect((await probeWebGpu(gpu(new Error('denied')))).capability.reason).toContain('denied');
  });

  it('a hardware adapter is available; a software fallback (SwiftShader) is not, with the reason', async () => {
    const hw = (await probeWebGpu(gpu(adapter({ f16: true })))).capability;
    expect(hw).toMatchObject({
      available: true,
      reason: null,
      hasAdapter: true,
      isFallbackAdapter: false,
      shaderF16: true,
      adapterName: 'acme rdna3',
    });
    const sw = (await probeWebGpu(gpu(adapter({ fallback: true })))).capability;
    expect(sw).toMatchObject({ available: false, hasAdapter: true, isFallbackAdapter: true, shaderF16: false });
    expect(sw.reason).toContain('software fallback (google swiftshader)');
    expect((await probeWebGpu(gpu(adapter({ fallback: true, legacyFlag: true })))).capability.isFallbackAdapter).toBe(
      true,
    );
  });
});

describe('chooseBackend', () => {
  const cap = async (a: AdapterLike | null) => (await probeWebGpu(gpu(a))).capability;

  it('auto: WebGPU on a hardware adapter, WASM with the reason otherwise', async () => {
    expect(chooseBackend(await cap(adapter()), 'auto', 'fp32')).toEqual({
      backend: 'webgpu',
      dtype: 'fp32',
      reason: null,
    });
    const none = chooseBackend(await cap(null), 'auto', 'fp32');
    expect(none.backend).toBe('wasm');
    expect(none.reason).toMatch(/^WASM because no WebGPU adapter/);
    expect(chooseBackend(await cap(adapter({ fallback: true })), 'auto', 'fp32').reason).toMatch(
      /^WASM because the only WebGPU adapter is a software fallback/,
    );
  });

  it('an explicit WebGPU request uses even a software adapter; an explicit WASM request needs no reason', async () => {
    expect(chooseBackend(await cap(adapter({ fallback: true })), 'webgpu', 'fp32')).toEqual({
      backend: 'webgpu',
      dtype: 'fp32',
      reason: null,
    });
    expect(chooseBackend(await cap(null), 'webgpu', 'fp32').backend).toBe('wasm');
    expect(chooseBackend(await cap(adapter()), 'wasm', 'fp32')).toEqual({
      backend: 'wasm',
      dtype: 'fp32',
      reason: null,
    });
  });

  it('fp16 only on WebGPU with shader-f16', async () => {
    expect(chooseBackend(await cap(adapter({ f16: true })), 'auto', 'fp16')).toEqual({
      backend: 'webgpu',
      dtype: 'fp16',
      reason: null,
    });
    expect(chooseBackend(await cap(adapter()), 'auto', 'fp16')).toEqual({
      backend: 'webgpu',
      dtype: 'fp32',
      reason: "fp32 because the WebGPU adapter lacks 'shader-f16'",
    });
    const wasm = chooseBackend(await cap(adapter({ f16: true })), 'wasm', 'fp16');
    expect(wasm).toEqual({ backend: 'wasm', dtype: 'fp32', reason: 'fp32 because fp16 needs the WebGPU backend' });
    expect(chooseBackend(await cap(null), 'auto', 'fp16').reason).toMatch(
      /^WASM because .*; fp32 because fp16 needs the WebGPU backend$/,
    );
  });
});

describe('chooseBackend with int8 (q8) weights', () => {
  it('q8 on WASM; on WebGPU fp32 with the reason (no int8 kernel there)', async () => {
    const cap = async (a: AdapterLike | null) => (await probeWebGpu(gpu(a))).capability;
    expect(chooseBackend(await cap(adapter()), 'wasm', 'q8')).toEqual({ backend: 'wasm', dtype: 'q8', reason: null });
    expect(chooseBackend(await cap(null), 'auto', 'q8')).toMatchObject({ backend: 'wasm', dtype: 'q8' });
    expect(chooseBackend(await cap(adapter({ f16: true })), 'auto', 'q8')).toEqual({
      backend: 'webgpu',
      dtype: 'fp32',
      reason: 'fp32 because int8 weights run on the WASM backend only',
    });
  });
});

describe('wasmThreadCount', () => {
  it('before a calibration: every core up to 4, and 1 without cross-origin isolation', () => {
    expect(wasmThreadCount(false, 16)).toBe(1);
    expect(wasmThreadCount(true, 1)).toBe(1);
    expect(wasmThreadCount(true, 2)).toBe(2);
    expect(wasmThreadCount(true, 3)).toBe(3);
    expect(wasmThreadCount(true, 32)).toBe(4);
    expect(wasmThreadCount(true, undefined)).toBe(1);
  });
});
