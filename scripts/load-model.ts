/** `Reloc3r.load` as the commands that run the network call it: their options, progress and notices on stderr. */
import { Reloc3r, type Dtype } from '../src/node.ts';
import { deviceForRuntime, type CliRuntime } from './cli-options.ts';
import { loadProgressPrinter } from './progress.ts';

export interface CommandLoadOptions {
  runtime: CliRuntime;
  dtype: Dtype;
  threads: number | undefined;
}

/** Loads `model` (--model) on the --runtime's device, printing the load's progress and then its notices. */
export async function loadModelForCommand(
  model: string,
  { runtime, dtype, threads }: CommandLoadOptions,
  stream: NodeJS.WriteStream = process.stderr,
): Promise<Reloc3r> {
  const reloc3r = await Reloc3r.load(model, {
    device: deviceForRuntime(runtime),
    dtype,
    threads,
    onProgress: loadProgressPrinter(stream),
  });
  for (const notice of reloc3r.info.notices) stream.write(`${notice}\n`);
  return reloc3r;
}
