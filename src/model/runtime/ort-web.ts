/**
 * OrtRuntime on onnxruntime-web's default build: WASM and WebGPU (JSEP) in the browser, WASM in Node (the
 * package's node export condition). For WASM-only sessions in a browser, ort-web-cpu.ts starts faster.
 */
import * as ort from 'onnxruntime-web';
import { ortWebBuild, type OrtWebOptions } from './ort-web-runtime.ts';
import type { OrtRuntime } from './types.ts';

export type { OrtWebOptions };

const build = ortWebBuild(ort, ['wasm', 'webgpu']);

export const ortWebFacts = build.facts;

export function createOrtWebRuntime(options: OrtWebOptions = {}): OrtRuntime {
  return build.create(options);
}
