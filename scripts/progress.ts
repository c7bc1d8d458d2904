/** Progress lines on stderr, one definition per kind, shared by the commands. */
import type { ByteProgress, LoadProgress } from '../src/api/types.ts';

const MB = 1024 * 1024;

/** A download progress line on stderr (bytes, %, speed, ETA; the countdown before a retry), redrawn in place on a terminal. */
export function progressPrinter(stream: NodeJS.WriteStream = process.stderr): (p: ByteProgress) => void {
  return (p) => {
    if (p.retry) {
      const { reason, inSeconds, nextAttempt, maxAttempts } = p.retry;
      const wait = `${p.file}: ${reason}; retrying in ${inSeconds} s (attempt ${nextAttempt} of ${maxAttempts})`;
      stream.write(stream.isTTY ? `\r\x1b[K${wait}` : `${wait}\n`);
      return;
    }
    const pct = p.percent === null ? '' : ` ${p.percent.toFixed(1)}%`;
    const total = p.total === null ? '' : ` / ${(p.total / MB).toFixed(1)} MB`;
    const eta = p.etaSeconds === null ? '' : `, ETA ${Math.ceil(p.etaSeconds)} s`;
    const line = `downloading ${p.file}: ${(p.loaded / MB).toFixed(1)} MB${total}${pct}, ${(p.bytesPerSecond / MB).toFixed(1)} MB/s${eta}`;
    if (stream.isTTY) stream.write(`\r\x1b[K${line}${p.done ? '\n' : ''}`);
    else if (p.done || p.attempt > 1) stream.write(`${line}\n`);
  };
}

/**
 * `Reloc3r.load`'s progress on stderr: the download line (progressPrinter) and one line when a derived fp16 / int8
 * copy has been written; reading the checkpoint and creating the sessions say nothing (they report no bytes).
 */
export function loadProgressPrinter(stream: NodeJS.WriteStream = process.stderr): (p: LoadProgress) => void {
  const printDownload = progressPrinter(stream);
  return (p) => {
    if (p.stage === 'download' && p.bytes) printDownload(p.bytes);
    if ((p.stage === 'convert-fp16' || p.stage === 'convert-q8') && p.bytes?.done) stream.write(`${p.message}\n`);
  };
}

/** Progress of a counted job (`what done/total detail`) on stderr: redrawn in place on a terminal, else ~10 lines. */
export function countProgress(
  what: string,
  stream: NodeJS.WriteStream = process.stderr,
): (done: number, total: number, detail: string) => void {
  let lastLogged = 0;
  return (done, total, detail) => {
    const line = `${what} ${done}/${total} ${detail}`;
    if (stream.isTTY) stream.write(`\r${line.padEnd(70)}${done === total ? '\n' : ''}`);
    else if (done === total || done - lastLogged >= Math.max(1, Math.ceil(total / 10))) {
      lastLogged = done;
      stream.write(`${line}\n`);
    }
  };
}
