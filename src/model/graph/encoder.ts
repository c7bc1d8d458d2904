/**
 * Encoder graph: `image` float32 [1, 3, H, W] -> `tokens` float32 [1, N, dec_dim], N = (H/p)·(W/p).
 * patch_embed Conv (weight as stored) -> enc_depth croco Blocks -> enc_norm -> decoder_embed.
 * H and W are dynamic; the token grid reaches the graph through the RoPE inputs `rope_cos`/`rope_sin`
 * [N, enc_head_dim] computed in TS (rope.ts), so one session serves every resolution and orientation.
 */
import type { Checkpoint } from '../checkpoint.ts';
import { type Reloc3rConfig, reloc3rDims } from '../config.ts';
import { type AttentionKind, type ComputeType, type Int8WeightForm, NetBuilder, type RopeValues } from './layers.ts';
import { ElemType } from './onnx-builder.ts';
import { gridPositionsInGraph, ropeTablesInGraph } from './rope-graph.ts';
import type { WeightLayout } from './initializers.ts';

export const ENCODER_IO = {
  image: 'image',
  ropeCos: 'rope_cos',
  ropeSin: 'rope_sin',
  tokens: 'tokens',
  /** Optional debug output: enc_norm output [N, enc_dim]. */
  encOut: 'enc_out',
  /** With ropeInGraph: this image's decoder RoPE tables [N, dec_head_dim], to feed the decoder as-is. */
  ropeCosDec: 'rope_cos_dec',
  ropeSinDec: 'rope_sin_dec',
  /** Between the parts of a split encoder: the residual stream after a part's last block [N, enc_dim]. */
  hiddenOut: 'enc_hidden_out',
  /** The next part's input of that stream. */
  hiddenIn: 'enc_hidden_in',
} as const;

/**
 * A consecutive range of encoder blocks [from, to) as a graph of its own. The first part (from 0) takes the
 * image and embeds its patches; every later part takes `enc_hidden_in`; the last (to = enc_depth) applies enc_norm
 * and decoder_embed and gives `tokens`; any other part gives `enc_hidden_out`. Running the parts back to back equals
 * the whole encoder; each session then holds (and, while it is created, stages) only its own blocks' weights.
 */
export interface EncoderBlockRange {
  from: number;
  to: number;
}

/** `parts` consecutive block ranges of near-equal size covering all `depth` blocks. */
export function encoderBlockRanges(depth: number, parts: number): EncoderBlockRange[] {
  if (!Number.isInteger(parts) || parts < 1 || parts > depth) {
    throw new Error(`encoderParts must be an integer from 1 to the encoder depth ${depth}, got ${parts}`);
  }
  return Array.from({ length: parts }, (_, i) => ({
    from: Math.round((i * depth) / parts),
    to: Math.round(((i + 1) * depth) / parts),
  }));
}

export interface GraphBuildOptions {
  computeType: ComputeType;
  /** Default 'plain' (portable). */
  attention?: AttentionKind;
  /** How int8 (q8) weights enter their matmuls; default 'unsigned' (exact on every CPU, layers.ts). */
  int8Weights?: Int8WeightForm;
  layout: (keys: readonly string[]) => WeightLayout;
  /** Also output intermediate tensors (for parity debugging). */
  debugOutputs?: boolean;
  /**
   * Encoder only (exported graphs): compute the RoPE tables in-graph from the image size instead of taking
   * `rope_cos`/`rope_sin` inputs, and also output the decoder's tables for this image (`rope_cos_dec`,
   * `rope_sin_dec`), so a native user feeds only images and passes encoder outputs on to the decoder.
   */
  ropeInGraph?: boolean;
}

export interface BuiltGraph {
  model: Uint8Array;
  layout: WeightLayout;
  /** Checkpoint keys this graph reads. */
  keys: string[];
  nodeCount: number;
}

export function buildEncoderGraph(
  config: Reloc3rConfig,
  checkpoint: Checkpoint,
  opts: GraphBuildOptions,
  blocks: EncoderBlockRange = { from: 0, to: config.encDepth },
): BuiltGraph {
  const { encHeadDim, decHeadDim } = reloc3rDims(config);
  const { from, to } = blocks;
  if (!Number.isInteger(from) || !Number.isInteger(to) || from < 0 || to > config.encDepth || from >= to) {
    throw new Error(`encoder block range [${from}, ${to}) is not within 0..${config.encDepth}`);
  }
  const first = from === 0;
  const last = to === config.encDepth;
  if (opts.ropeInGraph && !(first && last)) throw new Error('ropeInGraph needs the whole encoder in one graph');
  const name = first && last ? 'reloc3r_encoder' : `reloc3r_encoder_${from}_${to}`;
  const net = new NetBuilder(name, checkpoint, opts.layout, opts.computeType, opts.attention, opts.int8Weights);
  const g = net.g;
  const e = config.encEmbedDim;
  const p = config.patchSize;
  const image = first ? net.input(ENCODER_IO.image, [1, 3, 'height', 'width']) : undefined;
  let rope: RopeValues;
  let decRope: { cos: string; sin: string } | undefined;
  if (opts.ropeInGraph) {
    const pos = gridPositionsInGraph(g, ENCODER_IO.image, p);
    const enc = ropeTablesInGraph(g, pos, encHeadDim, config.ropeBase, 'rope_enc');
    rope = { cos: net.fromFloat32(enc.cos), sin: net.fromFloat32(enc.sin) };
    decRope = ropeTablesInGraph(g, pos, decHeadDim, config.ropeBase, 'rope_dec');
  } else {
    rope = {
      cos: net.input(ENCODER_IO.ropeCos, ['num_tokens', encHeadDim]),
      sin: net.input(ENCODER_IO.ropeSin, ['num_tokens', encHeadDim]),
    };
  }
  let x = image ? patchEmbed(net, config, image) : net.input(ENCODER_IO.hiddenIn, ['num_tokens', e]);
  for (let i = from; i < to; i++) {
    const b = `enc_blocks.${i}`;
    x = net.scope(b, () => {
      const a = net.add(
        x,
        net.selfAttention(net.layerNorm(x, `${b}.norm1`), `${b}.attn`, config.encNumHeads, encHeadDim, rope),
      );
      return net.add(a, net.mlp(net.layerNorm(a, `${b}.norm2`), `${b}.mlp`));
    });
  }
  if (!last) {
    net.output(x, ENCODER_IO.hiddenOut, ['num_tokens', e]);
    const partNodes = g.nodeCount;
    return { ...net.finish(), nodeCount: partNodes };
  }
  const normed = net.layerNorm(x, 'enc_norm');
  const embedded = net.linear(normed, 'decoder_embed'); // [N, dec_dim]
  const tokens = g.node('Reshape', [embedded, g.int64s([1, -1, config.decEmbedDim])]);
  net.output(tokens, ENCODER_IO.tokens, [1, 'num_tokens', config.decEmbedDim]);
  if (decRope) {
    g.output(decRope.cos, ENCODER_IO.ropeCosDec, ElemType.FLOAT, ['num_tokens', decHeadDim]);
    g.output(decRope.sin, ENCODER_IO.ropeSinDec, ElemType.FLOAT, ['num_tokens', decHeadDim]);
  }
  if (opts.debugOutputs) net.output(normed, ENCODER_IO.encOut, ['num_tokens', e]);
  const nodeCount = g.nodeCount;
  return { ...net.finish(), nodeCount };
}

/** patch_embed: Conv (weight as stored) on the image -> tokens [N, E] in row-major patch order. */
function patchEmbed(net: NetBuilder, config: Reloc3rConfig, image: string): string {
  const g = net.g;
  const p = config.patchSize;
  return net.scope('patch_embed', () => {
    const conv = g.node('Conv', [image, net.w('patch_embed.proj.weight'), net.w('patch_embed.proj.bias')], {
      kernel_shape: [p, p],
      strides: [p, p],
      dilations: [1, 1], // spelled out for JSEP (see decoder.ts)
      pads: [0, 0, 0, 0],
    }); // [1, E, H/p, W/p]
    const flat = g.node('Reshape', [conv, g.int64s([config.encEmbedDim, -1])]); // [E, N], tokens row-major
    return g.node('Transpose', [flat], { perm: [1, 0] }); // [N, E]
  });
}
