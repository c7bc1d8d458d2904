import { readFileSync } from 'node:fs';
import type { CliCommand } from '../cli-support.ts';

const root = new URL('../../', import.meta.url);
const versionOf = (dir: string): string =>
  (JSON.parse(readFileSync(new URL(`${dir}package.json`, root), 'utf8')) as { version: string }).version;

export const command: CliCommand = {
  name: 'version',
  summary: 'print the versions of this tool, onnxruntime and Node',
  usage: 'reloc3r version\n\nPrints the versions of reloc3r-web, onnxruntime-node, onnxruntime-web and Node.',
  async run() {
    const pkg = (name: string): string => versionOf(`node_modules/${name}/`);
    process.stdout.write(
      `reloc3r-web ${versionOf('')}\nonnxruntime-node ${pkg('onnxruntime-node')}\n` +
        `onnxruntime-web ${pkg('onnxruntime-web')}\nnode ${process.version}\n`,
    );
    return 0;
  },
};
