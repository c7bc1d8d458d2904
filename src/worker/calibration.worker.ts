/// <reference lib="webworker" />
/**
 * A throwaway worker that times the calibration block (src/model/graph/calibration-block.ts) in fp32 and int8 with
 * one WASM thread count, reports the medians and what ORT itself used, and is then terminated by the page.
 */
import { buildCalibrationGraph } from '../model/graph/calibration-block.ts';
import { errorMessage } from '../common/error-message.ts';
import { median } from '../geometry/statistics.ts';
import type { InferenceSession, Tensor } from '../model/runtime/types.ts';
import type { CalibrationEvent, CalibrationRequest } from './calibration-protocol.ts';

const scope = self as unknown as DedicatedWorkerGlobalScope;
const post = (event: CalibrationEvent): void => scope.postMessage(event);

async function calibrate(req: CalibrationRequest): Promise<void> {
  // ORT is imported lazily, as in the inference worker: its own chunk, which its pthread workers import. The
  // build the inference worker's WASM sessions use (ortBuildFor), so the timing is of the kernels that will run.
  const { createOrtWebCpuRuntime, ortWebCpuFacts: ortWebFacts } = await import('../model/runtime/ort-web-cpu.ts');
  const runtime = createOrtWebCpuRuntime({ numThreads: req.threads });
  post({ type: 'status', message: `${req.threads} thread${req.threads === 1 ? '' : 's'}: building the test graphs…` });
  const sessions: { session: InferenceSession; feeds: Record<string, Tensor>; times: number[] }[] = [];
  for (const dtype of ['fp32', 'q8'] as const) {
    const graph = buildCalibrationGraph(dtype);
    const session = await runtime.createSession(graph.model, graph.externalData, { backend: 'wasm' });
    const input = new Float32Array(graph.inputDims[0] * graph.inputDims[1]).map((_, i) => Math.sin(i) * 0.5);
    sessions.push({ session, feeds: { [graph.inputName]: runtime.float32(input, graph.inputDims) }, times: [] });
  }
  post({ type: 'status', message: `${req.threads} thread${req.threads === 1 ? '' : 's'}: timing fp32 and int8…` });
  for (let i = 0; i < req.warmup + req.runs; i++) {
    for (const s of sessions) {
      const t0 = performance.now();
      await s.session.run(s.feeds);
      if (i >= req.warmup) s.times.push(performance.now() - t0);
    }
  }
  for (const s of sessions) await s.session.release();
  const facts = ortWebFacts();
  post({
    type: 'measured',
    timing: {
      threads: req.threads,
      fp32Ms: median(sessions[0].times),
      q8Ms: median(sessions[1].times),
      ortThreads: facts.wasmThreads ?? 0,
    },
    ortVersion: facts.version,
    sharedArrayBuffer: typeof SharedArrayBuffer === 'function' && scope.crossOriginIsolated,
  });
}

// ORT's pthread workers import shared chunks, so this file may also run in them: only the real worker may start.
if (!scope.name.startsWith('em-pthread')) {
  scope.onmessage = (ev: MessageEvent<CalibrationRequest>) => {
    calibrate(ev.data).catch((e: unknown) => post({ type: 'error', message: errorMessage(e) }));
  };
}
