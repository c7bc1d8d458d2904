/**
 * Which ORT backend and dtype a load uses, and why, in words the UI shows.
 *
 * - WebGPU when `navigator.gpu.requestAdapter()` gives a hardware adapter. A software fallback adapter
 *   (SwiftShader: isFallbackAdapter) is used only when asked for explicitly, since WASM is much faster than it.
 * - Otherwise WASM (threads when cross-origin isolated), with the reason WebGPU was not used.
 * - fp16 only on WebGPU with the adapter feature `shader-f16` (without it ORT's JSEP silently computes garbage);
 *   fp32 otherwise, with the reason. q8 (int8 weights) only on WASM.
 * No DOM: the probe takes the `GPU` object (navigator.gpu of a window or worker) so Node tests can fake it.
 */
import type { BackendPreference, DtypePreference, RunBackend, WebGpuCapability } from './protocol.ts';
import { errorMessage } from '../common/error-message.ts';

/** The part of the WebGPU `GPU` interface the probe uses. */
export interface GpuLike {
  requestAdapter(options?: { powerPreference?: 'high-performance' | 'low-power' }): Promise<AdapterLike | null>;
}

export interface AdapterLike {
  readonly features: { has(name: string): boolean };
  readonly info?: { vendor?: string; architecture?: string; isFallbackAdapter?: boolean };
  /** Older Chromium builds put the flag on the adapter itself. */
  readonly isFallbackAdapter?: boolean;
}

export async function probeWebGpu(
  gpu: GpuLike | undefined,
): Promise<{ capability: WebGpuCapability; adapter: AdapterLike | null }> {
  const none = (reason: string): { capability: WebGpuCapability; adapter: null } => ({
    capability: {
      available: false,
      reason,
      hasAdapter: false,
      isFallbackAdapter: false,
      shaderF16: false,
      adapterName: null,
    },
    adapter: null,
  });
  if (!gpu || typeof gpu.requestAdapter !== 'function')
    return none('this browser has no WebGPU (navigator.gpu is missing)');
  let adapter: AdapterLike | null;
  try {
    adapter = await gpu.requestAdapter({ powerPreference: 'high-performance' });
  } catch (e) {
    return none(`WebGPU adapter request failed: ${errorMessage(e)}`);
  }
  if (!adapter) return none('no WebGPU adapter (WebGPU disabled or the GPU is blocklisted)');
  const isFallback = adapter.info?.isFallbackAdapter ?? adapter.isFallbackAdapter ?? false;
  const name = [adapter.info?.vendor, adapter.info?.architecture].filter((s) => s).join(' ') || 'unknown adapter';
  return {
    capability: {
      available: !isFallback,
      reason: isFallback ? `the only WebGPU adapter is a software fallback (${name}), slower than WASM` : null,
      hasAdapter: true,
      isFallbackAdapter: isFallback,
      shaderF16: adapter.features.has('shader-f16'),
      adapterName: name,
    },
    adapter,
  };
}

export interface BackendChoice {
  backend: RunBackend;
  dtype: DtypePreference;
  /** Why the result differs from the preference ('auto' prefers WebGPU), or null. */
  reason: string | null;
}

export function chooseBackend(
  cap: WebGpuCapability,
  backend: BackendPreference,
  dtype: DtypePreference,
): BackendChoice {
  const reasons: string[] = [];
  let chosen: RunBackend;
  if (backend === 'wasm') {
    chosen = 'wasm';
  } else if (backend === 'webgpu' && cap.hasAdapter) {
    chosen = 'webgpu';
  } else if (cap.available) {
    chosen = 'webgpu';
  } else {
    chosen = 'wasm';
    reasons.push(`WASM because ${cap.reason ?? 'WebGPU is unavailable'}`);
  }
  let chosenDtype: DtypePreference = dtype;
  if (dtype === 'q8' && chosen !== 'wasm') {
    // onnxruntime-web's WebGPU EP has no DynamicQuantizeMatMul kernel (each Linear would bounce to the CPU).
    chosenDtype = 'fp32';
    reasons.push('fp32 because int8 weights run on the WASM backend only');
  }
  if (dtype === 'fp16') {
    if (chosen !== 'webgpu') {
      chosenDtype = 'fp32';
      reasons.push('fp32 because fp16 needs the WebGPU backend');
    } else if (!cap.shaderF16) {
      chosenDtype = 'fp32';
      reasons.push("fp32 because the WebGPU adapter lacks 'shader-f16'");
    }
  }
  return { backend: chosen, dtype: chosenDtype, reason: reasons.length ? reasons.join('; ') : null };
}

/**
 * WASM threads for ORT until a calibration (thread-choice.ts) has measured this machine: every logical core, at
 * most 4, and only when SharedArrayBuffer exists (cross-origin isolated). Measured on a 2-core EPYC in headless
 * Chromium (results/bench-2026-12-13.md), a full-size 224 pair took 9.29 s with 2 threads against 13.7 s with 1,
 * so half the cores (ORT's own default) was wrong there; the calibration decides per machine.
 */
export function wasmThreadCount(crossOriginIsolated: boolean, hardwareConcurrency: number | undefined): number {
  if (!crossOriginIsolated) return 1;
  return Math.max(1, Math.min(4, Math.floor(hardwareConcurrency || 1)));
}
