/**
 * Reloc3r as ORT sessions built from a checkpoint: an encoder (one image -> tokens; one session, or several over
 * consecutive block ranges, see encoderParts) and a decoder with the pose head (two token sets -> raw rot9/t per view). Encode and decode are separate so video
 * localization can encode each frame once and decode it against many database images.
 *
 * How H, W reach the graphs: both graphs have dynamic token dims; the token grid enters as per-token RoPE
 * tables (rope.ts, computed here and cached per grid). One session per graph therefore serves every
 * resolution and orientation, and the weights are loaded once.
 */
import { type Checkpoint, validateCheckpoint } from './checkpoint.ts';
import { type Reloc3rConfig, reloc3rDims } from './config.ts';
import { DECODER_IO, buildDecoderGraph } from './graph/decoder.ts';
import { buildCrossAttentionProbeGraph, checkProbeBlocks, probeOutputName } from './graph/cross-attention-probe.ts';
import { ENCODER_IO, type BuiltGraph, buildEncoderGraph, encoderBlockRanges } from './graph/encoder.ts';
import type { AttentionKind, ComputeType } from './graph/layers.ts';
import { type WeightLayoutKind, planWeightLayout } from './graph/initializers.ts';
import { type RopeTables, ropeTables } from './rope.ts';
import { type ByteSource, canReadSync, freeOwned, readOwned } from '../checkpoint/byte-source.ts';
import { canReadSyncView } from '../checkpoint/sync-access-source.ts';
import { OnDemandBytes } from './runtime/external-data-on-demand.ts';
import { errorMessage } from '../common/error-message.ts';
import type { WeightDtype } from '../checkpoint/dtypes.ts';
import type { WeightIndex } from '../checkpoint/weight-index.ts';
import type {
  Backend,
  ExternalDataEntry,
  InferenceSession,
  OrtRuntime,
  SessionConfig,
  SessionMemoryOptions,
  Tensor,
} from './runtime/types.ts';

/**
 * The checkpoint bytes: the whole file in memory, a URL (onnxruntime-web fetches it), or a byte source. From a
 * byte source (the browser's Blob/File, a Node file handle), each session's ranges are read just before that
 * session is created and freed as soon as it exists, so the whole file is never in memory at once; from a source
 * that reads synchronously (a Blob in a worker), onnxruntime-web reads one tensor at a time while it creates the
 * session: the smallest footprint (results/footprint-2026-12-16.md).
 */
export type WeightsSource = Uint8Array | string | ByteSource;

export interface Reloc3rModelOptions {
  runtime: OrtRuntime;
  config: Reloc3rConfig;
  /** Tensor index of the checkpoint file (validated against `config` here). */
  index: WeightIndex;
  /** The whole checkpoint file in memory, (onnxruntime-web) its URL for ORT to fetch, or a byte source. */
  weights: WeightsSource;
  /**
   * The weights for sessions built after create() returned (the cross-attention probe), when `weights` is only
   * valid during create() (e.g. a file handle closed afterwards). Default: `weights`.
   */
  laterWeights?: WeightsSource;
  /** Default: the runtime's first backend ('cpu' for onnxruntime-node, 'wasm' for onnxruntime-web). */
  backend?: Backend;
  /** onnxruntime-node intra-op threads. */
  numThreads?: number;
  /** ORT memory options of every session (prepacking, arena, memory pattern, optimisation level). */
  sessionMemory?: SessionMemoryOptions;
  /** Attention form: 'plain' (default, portable) or 'mha' (com.microsoft MultiHeadAttention; see layers.ts). */
  attention?: AttentionKind;
  /** Activation dtype; 'float32' (default) is the reference for parity. */
  computeType?: ComputeType;
  /** Default: 'ranges' for bytes and readers (each session gets only its tensors), 'whole-file' for a URL. */
  layout?: WeightLayoutKind;
  /** Name of the external file as written into the graphs. Default 'model.safetensors'. */
  weightsFileName?: string;
  /**
   * Sessions the encoder is split into, over consecutive block ranges, created one after the other and run back
   * to back (default 1). Each session's weights are staged on their own, so creating the encoder never holds all
   * of its weights twice (onnxruntime-web copies a session's external data into its heap).
   */
  encoderParts?: number;
  /** Also return intermediate tensors (enc_norm and dec_norm outputs). */
  debugOutputs?: boolean;
  /**
   * Rewrites each graph before its session is created (debugging/validation, e.g. emulateFloat16Storage from
   * graph/fp16-emulation.ts). Inputs, outputs and external initializers must stay as they are.
   */
  transformGraph?: (model: Uint8Array, graph: 'encoder' | 'decoder') => Uint8Array;
}

/** One image's encoder output, reusable across decode calls. */
export interface EncodedImage {
  readonly rows: number;
  readonly cols: number;
  readonly numTokens: number;
  /** [1, N, dec_dim] float32, kept as the runtime's tensor so decode feeds it without a copy. */
  readonly tokens: Tensor;
  /** enc_norm output [N, enc_dim] when built with debugOutputs. */
  readonly encOut?: Float32Array;
}

export interface HeadOutput {
  /** fc_rot output, row-major 3x3 before the SVD orthogonalisation. */
  rot9: Float32Array;
  /** fc_t output (the raw, unnormalised translation). */
  t: Float32Array;
}

export interface PairPrediction {
  /** View-1 head: T_2from1 ("pose1"). */
  view1: HeadOutput;
  /** View-2 head: T_1from2 ("pose2to1", what the demos use). */
  view2: HeadOutput;
  /** dec_norm outputs [N1, dec_dim], [N2, dec_dim] when built with debugOutputs. */
  decOut?: [Float32Array, Float32Array];
}

/**
 * Decoder cross-attention probabilities (after softmax) of some blocks, in the golden files' layout:
 * `q1` [blocks, heads, N1, N2] (view-1 queries over view-2 keys), `q2` [blocks, heads, N2, N1]; tokens in
 * row-major patch order of each view's grid.
 */
export interface CrossAttentionMaps {
  blocks: number[];
  heads: number;
  /** Token grids (rows x cols) of view 1 and view 2. */
  grid1: { rows: number; cols: number };
  grid2: { rows: number; cols: number };
  q1: Float32Array;
  q2: Float32Array;
}

export interface Reloc3rModelInfo {
  runtime: OrtRuntime['name'];
  backend: Backend;
  computeType: ComputeType;
  attention: AttentionKind;
  /** Stored dtypes of the checkpoint (F16/BF16 are cast to the compute type in-graph). */
  weightDtypes: WeightDtype[];
  layout: WeightLayoutKind;
  /** Summed over the encoder's sessions. */
  encoder: { nodes: number; modelBytes: number; externalParts: number; sessions: number };
  decoder: { nodes: number; modelBytes: number; externalParts: number };
}

/** External data plus the buffers read for it here, which nothing else holds (freed once the session exists). */
interface SessionData {
  entries: ExternalDataEntry[];
  owned: Uint8Array[];
  onDemand: OnDemandBytes[];
}

async function externalData(
  graph: BuiltGraph,
  weights: WeightsSource,
  kind: WeightLayoutKind,
  runtime: OrtRuntime,
): Promise<SessionData> {
  const data: SessionData = { entries: [], owned: [], onDemand: [] };
  for (const part of graph.layout.parts) {
    const [s, e] = part.fileRange;
    if (typeof weights === 'string') {
      if (kind !== 'whole-file') throw new Error("weights given as a URL need layout 'whole-file'");
      data.entries.push({ path: part.path, data: weights });
    } else if (weights instanceof Uint8Array) {
      data.entries.push({ path: part.path, data: kind === 'whole-file' ? weights : weights.subarray(s, e) });
    } else {
      if (kind !== 'ranges') throw new Error("weights given as a byte source need layout 'ranges'");
      if (runtime.readsExternalDataOnDemand && canReadSync(weights)) {
        const bytes = canReadSyncView(weights)
          ? new OnDemandBytes(e - s, (offset, length) => weights.readSyncView(s + offset, length), true)
          : new OnDemandBytes(e - s, (offset, length) => weights.readSync(s + offset, length));
        data.onDemand.push(bytes);
        data.entries.push({ path: part.path, data: bytes });
        continue;
      }
      const bytes = await readOwned(weights, s, e - s, 'weights');
      data.owned.push(bytes);
      data.entries.push({ path: part.path, data: bytes });
    }
  }
  return data;
}

/**
 * Creates one session from its graph and weights; the bytes read for it are freed right after (ORT has copied
 * them into its heap), not left to a later garbage collection while the next session reads its own. A source
 * that reads synchronously is read by ORT itself, one tensor at a time (OnDemandBytes), on a runtime that can.
 */
async function createSessionFrom(
  runtime: OrtRuntime,
  model: Uint8Array,
  graph: BuiltGraph,
  weights: WeightsSource,
  kind: WeightLayoutKind,
  config: SessionConfig,
): Promise<InferenceSession> {
  const data = await externalData(graph, weights, kind, runtime);
  try {
    return await runtime.createSession(model, data.entries, config);
  } catch (e) {
    const readError = data.onDemand.find((d) => d.readError !== null)?.readError;
    if (readError === undefined) throw e;
    throw new Error(`reading the weights failed: ${errorMessage(readError)}`, { cause: e });
  } finally {
    data.owned.forEach(freeOwned);
    data.onDemand.forEach((d) => d.release());
  }
}

function floatData(t: Tensor): Float32Array {
  if (t.type !== 'float32') throw new Error(`expected a float32 output, got ${t.type}`);
  return (t.data as Float32Array).slice();
}

/** The float32 data of an output of known size (not copied: the caller copies it into its own array). */
function floatView(t: Tensor, length: number): Float32Array {
  if (t.type !== 'float32') throw new Error(`expected a float32 output, got ${t.type}`);
  const data = t.data as Float32Array;
  if (data.length !== length) throw new Error(`expected ${length} values, got ${data.length}`);
  return data;
}

export class Reloc3rModel {
  private readonly ropeCache = new Map<string, RopeTables>();
  private queue: Promise<unknown> = Promise.resolve();
  private disposed = false;

  private constructor(
    private readonly runtime: OrtRuntime,
    readonly config: Reloc3rConfig,
    /** The encoder's parts, in block order (see Reloc3rModelOptions.encoderParts). */
    private readonly encoders: InferenceSession[],
    private readonly decoder: InferenceSession,
    readonly info: Reloc3rModelInfo,
    private readonly debugOutputs: boolean,
    private readonly createProbeSession: (blocks: number[]) => Promise<InferenceSession>,
  ) {}

  /** The probe session of the last block list asked for (built on demand, see crossAttention). */
  private probe: { key: string; session: InferenceSession } | null = null;

  static async create(opts: Reloc3rModelOptions): Promise<Reloc3rModel> {
    const { runtime, config } = opts;
    const backend = opts.backend ?? runtime.backends[0];
    if (!runtime.backends.includes(backend)) throw new Error(`${runtime.name} has no backend '${backend}'`);
    if (typeof opts.weights === 'string' && !runtime.acceptsUrlData) {
      throw new Error(`${runtime.name} needs the weights as bytes, not a URL/path string`);
    }
    const kind: WeightLayoutKind = opts.layout ?? (typeof opts.weights === 'string' ? 'whole-file' : 'ranges');
    const computeType = opts.computeType ?? 'float32';
    const checkpoint: Checkpoint = validateCheckpoint(opts.index, config);
    if (opts.weights instanceof Uint8Array) {
      const end = Math.max(...[...checkpoint.tensors.values()].map((t) => t.byteOffset + t.byteLength));
      if (opts.weights.byteLength < end) {
        throw new Error(`weights hold ${opts.weights.byteLength} bytes but the header describes ${end}`);
      }
    }
    const fileName = opts.weightsFileName ?? 'model.safetensors';
    const attention = opts.attention ?? 'plain';
    const graphOpts = {
      computeType,
      attention,
      // onnxruntime-web's WASM int8 kernel is exact with signed weights (no load-time shift needed); native ORT's is
      // not on x86 CPUs without VNNI (layers.ts Int8WeightForm).
      int8Weights: runtime.name === 'onnxruntime-web' ? ('signed' as const) : ('unsigned' as const),
      debugOutputs: opts.debugOutputs ?? false,
      layout: (keys: readonly string[]) => planWeightLayout(checkpoint, keys, kind, fileName),
    };
    const sessionConfig: SessionConfig = { backend, numThreads: opts.numThreads, memory: opts.sessionMemory };
    const transform = opts.transformGraph ?? ((m: Uint8Array) => m);
    // One graph at a time: its protobuf (and its weights' staging) can be dropped once its session exists.
    const encoders: InferenceSession[] = [];
    const encGraphs: BuiltGraph[] = [];
    let decoder: InferenceSession;
    let decGraph: BuiltGraph;
    try {
      for (const range of encoderBlockRanges(config.encDepth, opts.encoderParts ?? 1)) {
        const graph = buildEncoderGraph(config, checkpoint, graphOpts, range);
        encGraphs.push(graph);
        const model = transform(graph.model, 'encoder');
        encoders.push(await createSessionFrom(runtime, model, graph, opts.weights, kind, sessionConfig));
      }
      decGraph = buildDecoderGraph(config, checkpoint, graphOpts);
      decoder = await createSessionFrom(
        runtime,
        transform(decGraph.model, 'decoder'),
        decGraph,
        opts.weights,
        kind,
        sessionConfig,
      );
    } catch (err) {
      await Promise.all(encoders.map((e) => e.release()));
      throw err;
    }
    const summary = (g: BuiltGraph) => ({
      nodes: g.nodeCount,
      modelBytes: g.model.byteLength,
      externalParts: g.layout.parts.length,
    });
    const info: Reloc3rModelInfo = {
      runtime: runtime.name,
      backend,
      computeType,
      attention,
      weightDtypes: checkpoint.dtypes,
      layout: kind,
      encoder: {
        nodes: encGraphs.reduce((n, g) => n + g.nodeCount, 0),
        modelBytes: encGraphs.reduce((n, g) => n + g.model.byteLength, 0),
        externalParts: encGraphs.reduce((n, g) => n + g.layout.parts.length, 0),
        sessions: encGraphs.length,
      },
      decoder: summary(decGraph),
    };
    const createProbeSession = async (blocks: number[]): Promise<InferenceSession> => {
      const graph = buildCrossAttentionProbeGraph(config, checkpoint, graphOpts, blocks);
      const weights = opts.laterWeights ?? opts.weights;
      return createSessionFrom(runtime, graph.model, graph, weights, kind, sessionConfig);
    };
    return new Reloc3rModel(runtime, config, encoders, decoder, info, graphOpts.debugOutputs, createProbeSession);
  }

  /** Runs jobs one at a time (an ORT session must not run concurrently with itself). */
  private serial<T>(job: () => Promise<T>): Promise<T> {
    const next = this.queue.then(() => {
      if (this.disposed) throw new Error('Reloc3rModel was disposed');
      return job();
    });
    this.queue = next.catch(() => undefined);
    return next;
  }

  private rope(rows: number, cols: number, headDim: number): RopeTables {
    const key = `${rows}x${cols}/${headDim}`;
    let tables = this.ropeCache.get(key);
    if (!tables) {
      tables = ropeTables(rows, cols, headDim, this.config.ropeBase);
      this.ropeCache.set(key, tables);
    }
    return tables;
  }

  private ropeFeeds(rows: number, cols: number, headDim: number): [Tensor, Tensor] {
    const r = this.rope(rows, cols, headDim);
    const dims = [rows * cols, headDim];
    return [this.runtime.float32(r.cos, dims), this.runtime.float32(r.sin, dims)];
  }

  /** Encodes one preprocessed image, float32 CHW [1, 3, height, width] in [-1, 1]; any multiples of the patch size. */
  encode(image: Float32Array, height: number, width: number): Promise<EncodedImage> {
    const p = this.config.patchSize;
    if (!Number.isInteger(height) || !Number.isInteger(width) || height <= 0 || width <= 0 || height % p || width % p) {
      throw new Error(`image size ${width}x${height} is not a positive multiple of the patch size ${p}`);
    }
    if (image.length !== 3 * height * width) {
      throw new Error(`image has ${image.length} values, expected 3*${height}*${width} = ${3 * height * width}`);
    }
    const rows = height / p;
    const cols = width / p;
    return this.serial(async () => {
      const [cos, sin] = this.ropeFeeds(rows, cols, reloc3rDims(this.config).encHeadDim);
      let out = await this.encoders[0].run({
        [ENCODER_IO.image]: this.runtime.float32(image, [1, 3, height, width]),
        [ENCODER_IO.ropeCos]: cos,
        [ENCODER_IO.ropeSin]: sin,
      });
      for (const part of this.encoders.slice(1)) {
        const hidden = out[ENCODER_IO.hiddenOut];
        out = await part.run({ [ENCODER_IO.hiddenIn]: hidden, [ENCODER_IO.ropeCos]: cos, [ENCODER_IO.ropeSin]: sin });
        hidden.dispose();
      }
      const encOut = this.debugOutputs ? floatData(out[ENCODER_IO.encOut]) : undefined;
      return { rows, cols, numTokens: rows * cols, tokens: out[ENCODER_IO.tokens], encOut };
    });
  }

  /** An encoded image from tokens kept elsewhere ([rows*cols, dec_dim] float32, e.g. a token cache's record). */
  encodedFromTokens(tokens: Float32Array, rows: number, cols: number): EncodedImage {
    const d = this.config.decEmbedDim;
    if (tokens.length !== rows * cols * d) {
      throw new Error(`kept tokens hold ${tokens.length} values, expected ${rows}*${cols}*${d} for this model`);
    }
    return { rows, cols, numTokens: rows * cols, tokens: this.runtime.float32(tokens, [1, rows * cols, d]) };
  }

  private checkTokens(...views: EncodedImage[]): void {
    const d = this.config.decEmbedDim;
    for (const v of views) {
      const dims = v.tokens.dims;
      if (dims.length !== 3 || dims[1] !== v.numTokens || dims[2] !== d) {
        throw new Error(
          `encoded tokens [${dims.join(', ')}] do not fit this model (expected [1, ${v.numTokens}, ${d}])`,
        );
      }
    }
  }

  /** Tokens and RoPE tables of both views, the inputs of the decoder and of the probe graph. */
  private decoderFeeds(view1: EncodedImage, view2: EncodedImage): Record<string, Tensor> {
    const hd = reloc3rDims(this.config).decHeadDim;
    const feeds: Record<string, Tensor> = {};
    [view1, view2].forEach((v, i) => {
      const [cos, sin] = this.ropeFeeds(v.rows, v.cols, hd);
      feeds[DECODER_IO.tokens[i]] = v.tokens;
      feeds[DECODER_IO.ropeCos[i]] = cos;
      feeds[DECODER_IO.ropeSin[i]] = sin;
    });
    return feeds;
  }

  /** Decodes a pair: view 1 attends to view 2 and vice versa; each view's head gives its raw pose. */
  decode(view1: EncodedImage, view2: EncodedImage): Promise<PairPrediction> {
    this.checkTokens(view1, view2);
    return this.serial(async () => {
      const out = await this.decoder.run(this.decoderFeeds(view1, view2));
      const head = (i: 0 | 1): HeadOutput => ({
        rot9: floatData(out[DECODER_IO.rot9[i]]),
        t: floatData(out[DECODER_IO.t[i]]),
      });
      const decOut: [Float32Array, Float32Array] | undefined = this.debugOutputs
        ? [floatData(out[DECODER_IO.decOut[0]]), floatData(out[DECODER_IO.decOut[1]])]
        : undefined;
      return { view1: head(0), view2: head(1), decOut };
    });
  }

  /**
   * Cross-attention probabilities of the given decoder blocks for an encoded pair. Runs a probe graph of its own
   * (blocks 0..max(blocks), no pose head), built on first use and kept for the next call with the same blocks;
   * the normal decode is not affected.
   */
  crossAttention(view1: EncodedImage, view2: EncodedImage, blocks: readonly number[]): Promise<CrossAttentionMaps> {
    const wanted = checkProbeBlocks(this.config, blocks);
    this.checkTokens(view1, view2);
    return this.serial(async () => {
      const key = wanted.join(',');
      if (this.probe?.key !== key) {
        const old = this.probe;
        this.probe = null;
        await old?.session.release();
        this.probe = { key, session: await this.createProbeSession(wanted) };
      }
      const out = await this.probe.session.run(this.decoderFeeds(view1, view2));
      const heads = this.config.decNumHeads;
      const per = heads * view1.numTokens * view2.numTokens;
      const q1 = new Float32Array(wanted.length * per);
      const q2 = new Float32Array(wanted.length * per);
      wanted.forEach((b, i) => {
        q1.set(floatView(out[probeOutputName(1, b)], per), i * per);
        q2.set(floatView(out[probeOutputName(2, b)], per), i * per);
      });
      return {
        blocks: wanted,
        heads,
        grid1: { rows: view1.rows, cols: view1.cols },
        grid2: { rows: view2.rows, cols: view2.cols },
        q1,
        q2,
      };
    });
  }

  /** Releases the sessions (waits for a run in progress). */
  async dispose(): Promise<void> {
    await this.serial(async () => {
      this.disposed = true;
      await Promise.all([
        ...this.encoders.map((e) => e.release()),
        this.decoder.release(),
        this.probe?.session.release(),
      ]);
      this.probe = null;
    }).catch(() => undefined);
  }
}
