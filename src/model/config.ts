/**
 * Reloc3r architecture from `config.json` as written by huggingface_hub's PyTorchModelHubMixin
 * (the constructor kwargs of `Reloc3rRelpose`, reference §1.1 and §2). Absent fields take the official
 * defaults; fields that do not change the network (`img_size`, `norm_layer`, `note`, ...) are ignored.
 */

export interface Reloc3rConfig {
  patchSize: number;
  encEmbedDim: number;
  encDepth: number;
  encNumHeads: number;
  decEmbedDim: number;
  decDepth: number;
  decNumHeads: number;
  mlpRatio: number;
  /** Cross-attention memory is layer-normed (`norm_y`); the released models use true. */
  normIm2InDec: boolean;
  /** 2D RoPE frequency base, from `pos_embed` = 'RoPE<base>' (official 'RoPE100'). */
  ropeBase: number;
}

export class ConfigError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'ConfigError';
  }
}

export const DEFAULT_RELOC3R_CONFIG: Readonly<Reloc3rConfig> = Object.freeze({
  patchSize: 16,
  encEmbedDim: 1024,
  encDepth: 24,
  encNumHeads: 16,
  decEmbedDim: 768,
  decDepth: 12,
  decNumHeads: 12,
  mlpRatio: 4,
  normIm2InDec: true,
  ropeBase: 100,
});

/** Derived sizes the graph and the checkpoint check need. */
export interface Reloc3rDims {
  encHeadDim: number;
  decHeadDim: number;
  encMlpHidden: number;
  decMlpHidden: number;
  /** Width of the pose head: 4·patch_size² (1024 for patch 16). */
  headWidth: number;
}

export function reloc3rDims(c: Reloc3rConfig): Reloc3rDims {
  return {
    encHeadDim: c.encEmbedDim / c.encNumHeads,
    decHeadDim: c.decEmbedDim / c.decNumHeads,
    // torch: nn.Linear(dim, int(dim * mlp_ratio))
    encMlpHidden: Math.trunc(c.encEmbedDim * c.mlpRatio),
    decMlpHidden: Math.trunc(c.decEmbedDim * c.mlpRatio),
    headWidth: 4 * c.patchSize * c.patchSize,
  };
}

function positiveInt(json: Record<string, unknown>, key: string, fallback: number): number {
  const v = json[key];
  if (v === undefined || v === null) return fallback;
  if (typeof v !== 'number' || !Number.isInteger(v) || v <= 0) {
    throw new ConfigError(`config.json: '${key}' must be a positive integer, got ${JSON.stringify(v)}`);
  }
  return v;
}

function parseRopeBase(v: unknown): number {
  if (v === undefined || v === null) return DEFAULT_RELOC3R_CONFIG.ropeBase;
  const m = typeof v === 'string' ? /^RoPE(\d+(?:\.\d+)?)$/.exec(v) : null;
  const base = m ? Number(m[1]) : NaN;
  if (!(base > 0)) {
    throw new ConfigError(`config.json: 'pos_embed' must be 'RoPE<base>' such as 'RoPE100', got ${JSON.stringify(v)}`);
  }
  return base;
}

/** Validates a parsed config.json (an object) and fills in the official defaults. */
export function parseReloc3rConfig(json: unknown): Reloc3rConfig {
  if (typeof json !== 'object' || json === null || Array.isArray(json)) {
    throw new ConfigError('config.json: expected a JSON object');
  }
  const j = json as Record<string, unknown>;
  const d = DEFAULT_RELOC3R_CONFIG;
  const mlp = j.mlp_ratio ?? d.mlpRatio;
  if (typeof mlp !== 'number' || !(mlp > 0)) {
    throw new ConfigError(`config.json: 'mlp_ratio' must be a positive number, got ${JSON.stringify(mlp)}`);
  }
  const normY = j.norm_im2_in_dec ?? d.normIm2InDec;
  if (typeof normY !== 'boolean') {
    throw new ConfigError(`config.json: 'norm_im2_in_dec' must be true or false, got ${JSON.stringify(normY)}`);
  }
  const config: Reloc3rConfig = {
    patchSize: positiveInt(j, 'patch_size', d.patchSize),
    encEmbedDim: positiveInt(j, 'enc_embed_dim', d.encEmbedDim),
    encDepth: positiveInt(j, 'enc_depth', d.encDepth),
    encNumHeads: positiveInt(j, 'enc_num_heads', d.encNumHeads),
    decEmbedDim: positiveInt(j, 'dec_embed_dim', d.decEmbedDim),
    decDepth: positiveInt(j, 'dec_depth', d.decDepth),
    decNumHeads: positiveInt(j, 'dec_num_heads', d.decNumHeads),
    mlpRatio: mlp,
    normIm2InDec: normY,
    ropeBase: parseRopeBase(j.pos_embed),
  };
  for (const [part, dim, heads] of [
    ['enc', config.encEmbedDim, config.encNumHeads],
    ['dec', config.decEmbedDim, config.decNumHeads],
  ] as const) {
    if (dim % heads !== 0) {
      throw new ConfigError(`config.json: ${part}_embed_dim ${dim} is not divisible by ${part}_num_heads ${heads}`);
    }
    // 2D RoPE splits each head into a row half and a column half, each rotated in (i, i + D/2) pairs.
    if ((dim / heads) % 4 !== 0) {
      throw new ConfigError(
        `config.json: ${part} head dim ${dim / heads} (${part}_embed_dim / ${part}_num_heads) must be a multiple of 4 for 2D RoPE`,
      );
    }
  }
  return config;
}
