/**
 * Node: the network as a PoseSource. Each image is decoded (sharp), given the data set's own pre-resize if it has
 * one (ScanNet1500: cv2 bilinear to 640x480), preprocessed (`wild`: the demo path, spec §3.1; `dataset`: the
 * evaluation path, spec §3.2, which needs K) and encoded once; its tokens are kept in a small LRU cache, since
 * data sets reuse images across pairs (Strecha: 11 images in 55 pairs) and localization reuses the keyframes.
 * Then the decoder gives both heads; T_1from2 (view-2 head) is what the evaluation scores.
 */
import { EvalDataError, type EvalImage } from '../../src/eval/dataset.ts';
import type { PoseSource } from '../../src/eval/pose-source.ts';
import { resolveCheckpointNode } from '../../src/weights/checkpoint-source-node.ts';
import { cvResizeLinear } from '../../src/image/cv-resize.ts';
import { decodeImageFile } from '../../src/image/decode-node.ts';
import { loadModelNode } from '../../src/model/load-model-node.ts';
import { checkpointForDtype, type WeightsDtype } from '../weights-dtype.ts';
import { DATASET_RESOLUTIONS, preprocessDatasetImage } from '../../src/image/preprocess-dataset.ts';
import { preprocessImage, type PreprocessedImage, type PreprocessMode } from '../../src/image/preprocess.ts';
import { encodeImage, transformsFromPrediction } from '../../src/pipeline/relative-pose.ts';
import type { EncodedImage, Reloc3rModel } from '../../src/model/reloc3r-model.ts';
import { log } from '../cli-support.ts';
import { ortRuntimeFor, type CliRuntime } from '../cli-options.ts';
import { progressPrinter } from '../progress.ts';

export type PreprocessKind = 'wild' | 'dataset';

export interface NetworkSourceOptions {
  res: PreprocessMode;
  preprocess: PreprocessKind;
  /** Encoded images kept (default 32). */
  cacheSize?: number;
  /** Shown in reports. */
  label: string;
}

/** Decode + pre-resize + preprocessing of one evaluation image. */
export async function prepareEvalImage(
  image: EvalImage,
  res: PreprocessMode,
  kind: PreprocessKind,
): Promise<PreprocessedImage> {
  let px = await decodeImageFile(image.path);
  if (image.resizeTo && (px.width !== image.resizeTo[0] || px.height !== image.resizeTo[1])) {
    const r = cvResizeLinear(px, image.resizeTo[0], image.resizeTo[1]);
    px = { data: r.data as Uint8Array, width: r.width, height: r.height, channels: 3 };
  }
  if (kind === 'wild') return preprocessImage(px, res);
  if (!image.K)
    throw new EvalDataError(`--preprocess dataset needs intrinsics K, and ${image.path} has none in the data set`);
  return preprocessDatasetImage(px, image.K, DATASET_RESOLUTIONS[res]);
}

/** A PoseSource over an already loaded model (the caller disposes the model, or lets `dispose` do it). */
export function networkPoseSource(model: Reloc3rModel, options: NetworkSourceOptions, ownsModel = false): PoseSource {
  const cacheSize = options.cacheSize ?? 32;
  const cache = new Map<string, Promise<EncodedImage>>();
  const encoded = (image: EvalImage): Promise<EncodedImage> => {
    const key = `${image.path}|${image.resizeTo?.join('x') ?? ''}|${JSON.stringify(image.K)}`;
    const hit = cache.get(key);
    if (hit) {
      cache.delete(key);
      cache.set(key, hit);
      return hit;
    }
    const job = prepareEvalImage(image, options.res, options.preprocess).then((pre) => encodeImage(model, pre));
    job.catch(() => cache.delete(key));
    cache.set(key, job);
    while (cache.size > cacheSize) cache.delete(cache.keys().next().value as string);
    return job;
  };
  return {
    name: options.label,
    kind: 'network',
    async estimate({ view1, view2 }) {
      const e1 = await encoded(view1);
      const e2 = await encoded(view2);
      return transformsFromPrediction(await model.decode(e1, e2));
    },
    async dispose() {
      cache.clear();
      if (ownsModel) await model.dispose();
    },
  };
}

/** Resolves `--model` (path, folder, URL, catalog name), loads it (onnxruntime-node by default) and wraps it. */
export async function loadNetworkPoseSource(
  spec: string,
  options: Omit<NetworkSourceOptions, 'label'> & { numThreads?: number; dtype?: WeightsDtype; runtime?: CliRuntime },
): Promise<PoseSource> {
  const checkpoint = await resolveCheckpointNode(spec, { onProgress: progressPrinter() });
  if (checkpoint.notice) log(checkpoint.notice);
  const dtype = options.dtype ?? 'fp32';
  const loaded = await loadModelNode(await checkpointForDtype(checkpoint, dtype), {
    runtime: await ortRuntimeFor(options.runtime ?? 'node', options.numThreads),
    numThreads: options.numThreads,
  });
  const { info } = loaded.model;
  const label = `${checkpoint.label} (${loaded.configFrom === 'config.json' ? 'config.json' : 'official architecture'}, ${info.runtime}/${info.backend}, ${dtype})`;
  return networkPoseSource(loaded.model, { ...options, label }, true);
}
