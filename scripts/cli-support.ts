/** Shared plumbing for CLI commands: a command shape, a user-facing error type, stderr logging. */

export interface CliCommand {
  /** Name typed after `reloc3r`. */
  readonly name: string;
  /** One line for `reloc3r --help`. */
  readonly summary: string;
  /** Full usage text for `reloc3r NAME --help`. */
  readonly usage: string;
  /** Runs the command; resolves to the process exit code. */
  run(argv: string[]): Promise<number>;
}

/** An error whose message is meant for the user as one clear line (no stack trace). */
export class CliError extends Error {
  constructor(message: string, readonly exitCode = 1) {
    super(message);
    this.name = 'CliError';
  }
}

/** Progress and logs go to stderr so that `--json` output on stdout stays one clean object. */
export function log(message: string): void {
  process.stderr.write(`${message}\n`);
}

export function writeJson(value: unknown): void {
  process.stdout.write(`${JSON.stringify(value)}\n`);
}
