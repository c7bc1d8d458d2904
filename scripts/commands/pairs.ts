import { writeFile } from 'node:fs/promises';
import { writePairsFile } from '../../src/geometry/formats/pairs-file.ts';
import { DEFAULT_PAIRS_MAX_ANGLE_DEG, pairsFromPoses } from '../../src/geometry/pairs-from-poses.ts';
import { CliError, log, parseCommandArgs, writeJson, type CliCommand } from '../cli-support.ts';
import { parsePositiveInt } from '../cli-options.ts';
import { readDatabase, readQueries } from '../visloc/run-visloc.ts';

const usage = `reloc3r pairs --from-poses --db DB [--queries Q] --top K [--max-angle DEG] [--out FILE] [--json]

Writes a retrieval list in the common 'QUERY DATABASE' pairs format (one pair per line, best first: what
reloc3r visloc --pairs, hloc and NetVLAD tools read) made from GT poses alone, no image content: for each
query, the database images whose optical axis is within --max-angle of the query's, nearest camera centre
first (the idea of hloc's pairs-from-poses). A reference to judge image retrieval against (reloc3r eval
--visloc --retrieve K --reference-pairs FILE), or a good list where the poses are known.

  --from-poses     make the list from GT poses (the only method of this command)
  --db DB          a posed database folder, as reloc3r visloc --db reads it (see reloc3r visloc --help)
  --queries Q      posed queries (default: the database itself, each image against the others; 7 Scenes /
                   Cambridge: the test split)
  --top K          database images per query (fewer where fewer lie within the angle)
  --max-angle DEG  largest angle between the optical axes, degrees (default ${DEFAULT_PAIRS_MAX_ANGLE_DEG})
  --out FILE       write the list there (default: stdout)
  --json           print one JSON object instead: {"pairs": [{"query", "database"}], "top", "maxAngleDeg", ...}
  --tum-trajectory FILE, --tum-images DIR   a TUM database's trajectory and image folder (inside --db)`;

export const command: CliCommand = {
  name: 'pairs',
  summary: 'retrieval pairs file (QUERY DATABASE lines) from GT poses: nearest centres within a viewing angle',
  usage,
  async run(argv) {
    const { values: v } = parseCommandArgs('pairs', argv, {
      allowPositionals: false,
      strict: true,
      options: {
        'from-poses': { type: 'boolean', default: false },
        db: { type: 'string' },
        queries: { type: 'string' },
        top: { type: 'string' },
        'max-angle': { type: 'string' },
        out: { type: 'string' },
        json: { type: 'boolean', default: false },
        'tum-trajectory': { type: 'string' },
        'tum-images': { type: 'string' },
      },
    });
    if (!v['from-poses']) throw new CliError('give --from-poses (pairs from GT poses; see reloc3r pairs --help)', 2);
    if (!v.db) throw new CliError('--db DB is required (see reloc3r pairs --help)', 2);
    const top = parsePositiveInt(v.top, '--top');
    if (top === undefined) throw new CliError('--top K is required (database images per query)', 2);
    const maxAngleDeg = v['max-angle'] === undefined ? DEFAULT_PAIRS_MAX_ANGLE_DEG : Number(v['max-angle']);
    if (v['max-angle'] !== undefined && (v['max-angle'].trim() === '' || !(maxAngleDeg >= 0 && maxAngleDeg <= 180)))
      throw new CliError(`--max-angle must be a number of degrees within 0..180, got '${v['max-angle']}'`, 2);
    if (v.json && v.out !== undefined) throw new CliError('give --out FILE or --json, not both', 2);

    const { db, root } = await readDatabase(v.db, { tumTrajectory: v['tum-trajectory'], tumImages: v['tum-images'] });
    const { queries, haveGt } = await readQueries(v.queries ?? v.db, db, root);
    if (!haveGt) throw new CliError('pairs from poses need posed queries (GT): give a posed --queries folder', 2);
    const pairs = pairsFromPoses(
      queries.map((q) => ({ name: q.name, camToWorld: q.camToWorld as number[][] })),
      db.images,
      { top, maxAngleDeg },
    );
    const short = pairs.filter((p) => p.database.length < top);
    log(
      `${db.name} (${db.format}): ${pairs.length} queries against ${db.images.length} database images, top ${top} within ${maxAngleDeg} deg` +
        (short.length
          ? `; ${short.length} queries have fewer (${short.filter((p) => p.database.length === 0).length} none)`
          : ''),
    );
    if (v.json) {
      writeJson({ database: db.name, format: db.format, top, maxAngleDeg, pairs });
      return 0;
    }
    const text = writePairsFile(pairs.filter((p) => p.database.length > 0));
    if (v.out === undefined) {
      process.stdout.write(text);
      return 0;
    }
    try {
      await writeFile(v.out, text);
    } catch (e) {
      throw new CliError(`cannot write the pairs file to ${v.out} (${(e as NodeJS.ErrnoException).code ?? String(e)})`);
    }
    log(`pairs file written to ${v.out}`);
    return 0;
  },
};
