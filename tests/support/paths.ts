import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

/** Repository root and the `../shared` folder beside it (golden data, real data sets, docs). */
export const repoRoot = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
export const sharedDir = resolve(repoRoot, '../shared');
export const goldenDir = join(sharedDir, 'golden');
export const dataDir = join(sharedDir, 'data');
export const smallModelDir = join(goldenDir, 'reloc3r-small');
