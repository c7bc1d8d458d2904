/**
 * The network as a visual-localization engine: each image loaded by the caller's `load` (decode +
 * preprocess, platform-specific), encoded once; its global descriptor (retrieval.ts) is the normalised mean of
 * the encoder tokens; relate() is one decoder pass whose view-2 head is T_dbFromQuery.
 *
 * With `tokens` (a persistent token cache, token-cache.ts), a database image is first looked up there: a hit skips
 * the decode and the encoder pass; a miss is encoded and its tokens handed to `tokens.save`.
 */
import type { Mat4Rows } from '../geometry/mat4.ts';
import type { PreprocessedImage } from '../image/preprocess.ts';
import type { EncodedImage, Reloc3rModel } from '../model/reloc3r-model.ts';
import { encodeImage, transformsFromPrediction } from './relative-pose.ts';
import { globalDescriptor } from './retrieval.ts';
import type { TokenRecord } from './token-cache.ts';
import type { VislocEngine, VislocImage } from './visloc.ts';

export interface NetworkView {
  enc: EncodedImage;
  descriptor: Float32Array;
  /** 'network': encoded here; 'token-cache': read back from the persistent token cache. */
  source: 'network' | 'token-cache';
}

/** Where database tokens are kept between sessions. */
export interface DatabaseTokens {
  load(image: VislocImage): Promise<TokenRecord | null>;
  save(image: VislocImage, record: TokenRecord): Promise<void>;
}

export function networkVislocEngine(
  model: Reloc3rModel,
  load: (image: VislocImage) => Promise<PreprocessedImage>,
  name = 'Reloc3r',
  tokens?: DatabaseTokens,
): VislocEngine<NetworkView> {
  const dim = model.config.decEmbedDim;
  return {
    name,
    hasDescriptors: true,
    async encode(image, role) {
      const kept = role === 'database' && tokens ? await tokens.load(image) : null;
      if (kept && kept.dim === dim) {
        const enc = model.encodedFromTokens(kept.data, kept.rows, kept.cols);
        return { enc, descriptor: globalDescriptor(kept.data, enc.numTokens, dim), source: 'token-cache' };
      }
      const enc = await encodeImage(model, await load(image));
      const data = (await enc.tokens.getData()) as Float32Array;
      if (role === 'database' && tokens) await tokens.save(image, { rows: enc.rows, cols: enc.cols, dim, data });
      return { enc, descriptor: globalDescriptor(data, enc.numTokens, dim), source: 'network' };
    },
    descriptor: (view) => view.descriptor,
    async relate(db, query): Promise<Mat4Rows> {
      return transformsFromPrediction(await model.decode(db.enc, query.enc)).T_1from2;
    },
    release(view) {
      view.enc.tokens.dispose();
    },
  };
}
