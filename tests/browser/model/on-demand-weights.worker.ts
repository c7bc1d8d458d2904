/// <reference lib="webworker" />
// The app's weights path where the app runs it, in a Web Worker: a Blob read by ORT one tensor at a time.
import { Reloc3rModel } from '../../../src/model/reloc3r-model.ts';
import { OnDemandBytes } from '../../../src/model/runtime/external-data-on-demand.ts';
import { createOrtWebRuntime } from '../../../src/model/runtime/ort-web.ts';
import { createOrtWebCpuRuntime } from '../../../src/model/runtime/ort-web-cpu.ts';
import type { OrtRuntime } from '../../../src/model/runtime/types.ts';
import type { Reloc3rConfig } from '../../../src/model/config.ts';
import type { WeightIndex } from '../../../src/checkpoint/weight-index.ts';
import { weightsSource } from '../../../src/worker/model-source.ts';
import { type GoldenCase, type ParityErrors, measureParity } from '../../support/reloc3r-golden.ts';
import { errorMessage } from '../../../src/common/error-message.ts';

export interface OnDemandRequest {
  weights: Blob;
  config: Reloc3rConfig;
  index: WeightIndex;
  encoderParts: number;
  cases: GoldenCase[];
  /** onnxruntime-web build: 'cpu' (onnxruntime-web/wasm, the app's WASM) or 'default' (JSEP). */
  build: 'cpu' | 'default';
}

export type OnDemandReply =
  | { ok: true; onDemandParts: number; otherParts: number; expectedParts: number; errors: ParityErrors[] }
  | { ok: false; message: string };

self.onmessage = async (ev: MessageEvent<OnDemandRequest>) => {
  const req = ev.data;
  try {
    const runtime = (req.build === 'cpu' ? createOrtWebCpuRuntime : createOrtWebRuntime)({ numThreads: 1 });
    let onDemandParts = 0;
    let otherParts = 0;
    const recording: OrtRuntime = {
      ...runtime,
      createSession(graph, externalData, config) {
        for (const e of externalData)
          if (e.data instanceof OnDemandBytes) onDemandParts++;
          else otherParts++;
        return runtime.createSession(graph, externalData, config);
      },
    };
    const model = await Reloc3rModel.create({
      runtime: recording,
      config: req.config,
      index: req.index,
      weights: weightsSource(req.weights),
      encoderParts: req.encoderParts,
      debugOutputs: true,
    });
    const errors: ParityErrors[] = [];
    for (const c of req.cases) errors.push(await measureParity(model, c));
    const expectedParts = model.info.encoder.externalParts + model.info.decoder.externalParts;
    await model.dispose();
    postMessage({ ok: true, onDemandParts, otherParts, expectedParts, errors } satisfies OnDemandReply);
  } catch (e) {
    postMessage({ ok: false, message: errorMessage(e) } satisfies OnDemandReply);
  }
};
