/**
 * OrtRuntime on onnxruntime-web's CPU-only build (`onnxruntime-web/wasm`: the 14.8 MB plain WASM, no WebGPU):
 * the browser's WASM sessions. The default build's JSEP WASM (29.5 MB, ort-web.ts) also serves WebGPU, and its
 * WASM sessions start 20-25 % slower (results/session-start-2026-12-16.md). In Node, ort-web.ts is this build.
 */
import * as ort from 'onnxruntime-web/wasm';
import { ortWebBuild, type OrtWebOptions } from './ort-web-runtime.ts';
import type { OrtRuntime } from './types.ts';

const build = ortWebBuild(ort, ['wasm']);

export const ortWebCpuFacts = build.facts;

export function createOrtWebCpuRuntime(options: OrtWebOptions = {}): OrtRuntime {
  return build.create(options);
}
