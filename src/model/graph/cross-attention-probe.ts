/**
 * Cross-attention probe graph: the decoder's blocks 0..max(blocks) on both views, exporting the cross-attention
 * probabilities (after softmax, after RoPE) of the requested blocks instead of the pose:
 * `cross_attn1_b{i}` [heads, N1, N2] (view-1 queries over view-2 keys) and `cross_attn2_b{i}` [heads, N2, N1].
 * Same inputs as the decoder graph. A graph of its own, built only when asked, so the normal decoder graph and its
 * speed are untouched; it stops at the last requested block, so probing an early block runs (and loads) less.
 */
import type { Checkpoint } from '../checkpoint.ts';
import type { Reloc3rConfig } from '../config.ts';
import { decoderBlock, decoderInputs } from './decoder.ts';
import type { BuiltGraph, GraphBuildOptions } from './encoder.ts';
import { NetBuilder } from './layers.ts';

export const probeOutputName = (view: 1 | 2, block: number): string => `cross_attn${view}_b${block}`;

/** The block the paper's attention figures show: dec_blocks[5] of 12; the middle block for other depths. */
export function defaultProbeBlock(config: Reloc3rConfig): number {
  return Math.floor((config.decDepth - 1) / 2);
}

/** Checks a block list against the decoder depth; returns it sorted, without repeats. */
export function checkProbeBlocks(config: Reloc3rConfig, blocks: readonly number[]): number[] {
  if (blocks.length === 0) throw new Error('cross-attention probe: no decoder block asked for');
  for (const b of blocks) {
    if (!Number.isInteger(b) || b < 0 || b >= config.decDepth) {
      throw new Error(
        `cross-attention probe: block ${b} does not exist (the decoder has blocks 0..${config.decDepth - 1})`,
      );
    }
  }
  return [...new Set(blocks)].sort((a, b) => a - b);
}

export function buildCrossAttentionProbeGraph(
  config: Reloc3rConfig,
  checkpoint: Checkpoint,
  opts: GraphBuildOptions,
  blocks: readonly number[],
): BuiltGraph {
  const wanted = checkProbeBlocks(config, blocks);
  // Plain attention whatever the model uses: MultiHeadAttention never materialises the probabilities.
  const net = new NetBuilder(
    'reloc3r_cross_attention_probe',
    checkpoint,
    opts.layout,
    opts.computeType,
    'plain',
    opts.int8Weights,
  );
  const views = decoderInputs(net, config);
  const heads = config.decNumHeads;
  let [f1, f2] = [views[0].x, views[1].x];
  for (let i = 0; i <= wanted[wanted.length - 1]; i++) {
    const [p1, p2] = [f1, f2];
    const probe = wanted.includes(i);
    const out = (view: 1 | 2, nq: string, nk: string) =>
      probe ? (p: string) => net.output(p, probeOutputName(view, i), [heads, nq, nk]) : undefined;
    const [r1, r2] = [views[0].rope, views[1].rope];
    f1 = net.scope(`view1/dec_blocks.${i}`, () =>
      decoderBlock(net, config, i, p1, p2, r1, r2, out(1, views[0].n, views[1].n)),
    );
    f2 = net.scope(`view2/dec_blocks.${i}`, () =>
      decoderBlock(net, config, i, p2, p1, r2, r1, out(2, views[1].n, views[0].n)),
    );
  }
  const nodeCount = net.g.nodeCount;
  return { ...net.finish(), nodeCount };
}
