/**
 * Decoder + pose head graph: `tokens1` [1, N1, dec_dim], `tokens2` [1, N2, dec_dim] (N1 and N2 may differ)
 * with each view's RoPE tables -> raw head outputs `rot9_1` [1, 9], `t_1` [1, 3] (view-1 head, T_2from1)
 * and `rot9_2`, `t_2` (view-2 head, T_1from2 = "pose2to1"). The 9D -> SO(3) step happens in TS.
 *
 * One set of dec_blocks weights serves both streams, updated in lock-step (reference §1.6).
 */
import type { Checkpoint } from '../checkpoint.ts';
import { type Reloc3rConfig, reloc3rDims } from '../config.ts';
import type { BuiltGraph, GraphBuildOptions } from './encoder.ts';
import { NetBuilder, type RopeValues } from './layers.ts';

export const DECODER_IO = {
  tokens: ['tokens1', 'tokens2'],
  ropeCos: ['rope_cos1', 'rope_cos2'],
  ropeSin: ['rope_sin1', 'rope_sin2'],
  rot9: ['rot9_1', 'rot9_2'],
  t: ['t_1', 't_2'],
  /** Optional debug outputs: dec_norm output per view [N, dec_dim]. */
  decOut: ['dec_out1', 'dec_out2'],
} as const;

/**
 * croco DecoderBlock: self-attn, cross-attn to the normed memory, MLP (pre-norm, residuals).
 * `onCrossProbabilities` receives the cross-attention probabilities [heads, Nx, Ny].
 */
export function decoderBlock(
  net: NetBuilder,
  config: Reloc3rConfig,
  i: number,
  x: string,
  y: string,
  rx: RopeValues,
  ry: RopeValues,
  onCrossProbabilities?: (probabilities: string) => void,
): string {
  const b = `dec_blocks.${i}`;
  const heads = config.decNumHeads;
  const hd = reloc3rDims(config).decHeadDim;
  const a = net.add(x, net.selfAttention(net.layerNorm(x, `${b}.norm1`), `${b}.attn`, heads, hd, rx));
  const mem = config.normIm2InDec ? net.layerNorm(y, `${b}.norm_y`) : y;
  const cross = net.crossAttention(
    net.layerNorm(a, `${b}.norm2`),
    mem,
    `${b}.cross_attn`,
    heads,
    hd,
    rx,
    ry,
    onCrossProbabilities,
  );
  const c = net.add(a, cross);
  return net.add(c, net.mlp(net.layerNorm(c, `${b}.norm3`), `${b}.mlp`));
}

/** PoseHead (reference §1.7) on [N, dec_dim] -> { rot9 [1, 9], t [1, 3] }. */
function poseHead(net: NetBuilder, config: Reloc3rConfig, x: string): { rot9: string; t: string } {
  const g = net.g;
  const width = reloc3rDims(config).headWidth;
  const proj = net.linear(x, 'pose_head.proj'); // [N, width]
  let f = proj;
  for (let r = 0; r < 2; r++) {
    const inp = f;
    let h = inp;
    for (let c = 1; c <= 3; c++) {
      const name = `pose_head.res_conv.${r}.res_conv${c}`;
      h = net.scope(name, () => g.node('Relu', [net.conv1x1AsLinear(h, name, width)]));
    }
    f = net.add(inp, h); // the last ReLU comes before the residual add
  }
  const pooled = g.node('ReduceMean', [f, g.int64s([0])], { keepdims: 1 }); // [1, width]
  const m0 = g.node('Relu', [net.linear(pooled, 'pose_head.more_mlps.0')]);
  const m2 = g.node('Relu', [net.linear(m0, 'pose_head.more_mlps.2')]);
  return { t: net.linear(m2, 'pose_head.fc_t'), rot9: net.linear(m2, 'pose_head.fc_rot') };
}

export interface DecoderInput {
  /** Symbolic token count of the view ('num_tokens1' / 'num_tokens2'). */
  n: string;
  /** The view's tokens as [N, dec_dim]. */
  x: string;
  rope: RopeValues;
}

/** The decoder's graph inputs (tokens and RoPE tables of both views), shared by the decoder and the probe. */
export function decoderInputs(net: NetBuilder, config: Reloc3rConfig): [DecoderInput, DecoderInput] {
  const { decHeadDim } = reloc3rDims(config);
  const g = net.g;
  const dd = config.decEmbedDim;
  const input = (v: 0 | 1): DecoderInput => {
    const n = `num_tokens${v + 1}`;
    const tokens = net.input(DECODER_IO.tokens[v], [1, n, dd]);
    return {
      n,
      x: g.node('Reshape', [tokens, g.int64s([-1, dd])]),
      rope: {
        cos: net.input(DECODER_IO.ropeCos[v], [n, decHeadDim]),
        sin: net.input(DECODER_IO.ropeSin[v], [n, decHeadDim]),
      } satisfies RopeValues,
    };
  };
  return [input(0), input(1)];
}

export function buildDecoderGraph(config: Reloc3rConfig, checkpoint: Checkpoint, opts: GraphBuildOptions): BuiltGraph {
  const net = new NetBuilder(
    'reloc3r_decoder',
    checkpoint,
    opts.layout,
    opts.computeType,
    opts.attention,
    opts.int8Weights,
  );
  const g = net.g;
  const dd = config.decEmbedDim;
  const views = decoderInputs(net, config);
  let [f1, f2] = [views[0].x, views[1].x];
  for (let i = 0; i < config.decDepth; i++) {
    // Both streams read the previous layer's outputs (view 2 never sees view 1's layer-i output).
    const [p1, p2] = [f1, f2];
    f1 = net.scope(`view1/dec_blocks.${i}`, () => decoderBlock(net, config, i, p1, p2, views[0].rope, views[1].rope));
    f2 = net.scope(`view2/dec_blocks.${i}`, () => decoderBlock(net, config, i, p2, p1, views[1].rope, views[0].rope));
  }
  [f1, f2].forEach((f, v) => {
    // dec_norm and the head in float32 whatever the compute type (reference: LayerNorm is fp32 under autocast,
    // and autocast is disabled for the head).
    net.scope(`view${v + 1}`, () =>
      net.float32Region((toFloat32) => {
        const normed = net.layerNorm(toFloat32(f), 'dec_norm');
        const head = poseHead(net, config, normed);
        net.output(head.rot9, DECODER_IO.rot9[v], [1, 9]);
        net.output(head.t, DECODER_IO.t[v], [1, 3]);
        if (opts.debugOutputs) net.output(normed, DECODER_IO.decOut[v], [views[v].n, dd]);
      }),
    );
  });
  const nodeCount = g.nodeCount;
  return { ...net.finish(), nodeCount };
}
