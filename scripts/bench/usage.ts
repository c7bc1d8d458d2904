/**
 * `reloc3r bench [SUBCOMMAND] --help` texts, kept apart from the runners so the CLI prints them without loading
 * Vite, Playwright or onnxruntime.
 */

const CHECKPOINT_NOTE = `Every subcommand runs on the same random full-size checkpoint (official keys and shapes, generated once
into $RELOC3R_BENCH_DIR, default <tmp>/reloc3r-bench), or on --checkpoint FILE (which must have the official
keys and shapes).`;

export const BENCH_SUBCOMMANDS = `Subcommands:
  stages      (default) each pipeline stage, side by side on every backend; writes results/
  localize    video localization frames/s, keyframe token cache vs naive
  full-size   the full-size model end to end on every runtime, fp32 and fp16, with peak memory
  memory      peak memory of one runtime / weight layout, one JSON line
  visloc      visual localization per query: retrieval, encoder, K decoder passes, averaging (K = 2, 5, 10)
  q8-deviation  how far int8 (q8) weights move the poses from fp32, per golden case
  int8-matmul   matmul micro-benchmark: fp32 vs three int8 forms, GFLOP/s
  int8-ops      per-op-type time of one encoder and one decoder block, fp32 vs int8 (ORT profiler)
  footprint     Chromium WASM tree PSS and session start per way of loading, next to onnxruntime-node`;

export const BENCH_USAGE = `reloc3r bench [stages] [options]          (npm run bench -- [options])
reloc3r bench localize|full-size|memory|visloc|q8-deviation|int8-matmul|int8-ops|footprint [options]   (reloc3r bench SUBCOMMAND --help)

${BENCH_SUBCOMMANDS}

${CHECKPOINT_NOTE}

\`reloc3r bench stages\`:

Times the pipeline stages (preprocess, encoder, decoder + head, SVD + motion averaging, whole pair) of the
full-size Reloc3r architecture with random weights (official key layout; generated once into
$RELOC3R_BENCH_DIR, default <tmp>/reloc3r-bench), side by side: onnxruntime-node CPU, onnxruntime-web WASM in
Node, Chromium WASM (headless /usr/bin/chromium, the app's web/bench.html page, weights by URL). int8 rows:
the checkpoint's q8 copy on onnxruntime-node and on Chromium WASM (first --chromium-threads count), each stepped
in the same rounds as its fp32 row and onnxruntime-node, with its int8/fp32 ratio, session creation and peak
memory, and the int8 kernels alone (the app's thread calibration block in Chromium, 1 thread and each
--chromium-threads count), the floor of that ratio. Also the fp16 checkpoint's load time and memory, and video
frames/s with and without the keyframe token cache. Writes results/bench-<date>.md and .json and prints the markdown. Takes 25-40 min on 2 cores with the
defaults.

  --res 224,512          input sizes (224 = 224x224, 512 = 512x384)          default 224,512
  --backends LIST        node,wasm,chromium                                    default all three
  --runs N               timed runs per backend and size (median)             default 3
  --warmup N             untimed warm-up runs                                  default 1
  --threads N            onnxruntime-node / Node WASM threads                  default: logical cores
  --chromium-threads L   Chromium WASM thread counts, one row each            default: cores and the app's choice
  --no-fp16              skip the fp16-checkpoint load rows
  --no-int8              skip the int8 (q8) rows
  --int8-only            only the int8 rows and the fp32 rows they are compared with (no fp16, video, Node WASM)
  --no-video             skip the video frames/s rows
  --video-queries N      query frames per localize run                         default 3
  --video-rounds N       localize rounds (cached and naive each)               default 2
  --quick                --res 224 --runs 1 --no-fp16, video 2 frames x 1 round (a few minutes)
  --checkpoint FILE      use this full-size checkpoint instead of the random one
  --out DIR              where to write the results                            default results/
  --no-write             print only
  --update-readme        also replace the README's benchmark section with this run's tables
  --json                 print the JSON report instead of the markdown
  --render FILE.json     re-render a saved report's markdown (and README with --update-readme); runs nothing`;

export const BENCH_LOCALIZE_USAGE = `reloc3r bench localize [options]

Video localization throughput on the full-size architecture (onnxruntime-node CPU): every query frame against
two keyframes with the keyframe token cache vs the naive flow (keyframes re-encoded per frame), stepped side by
side in one process; frames/s, speed-ups and the operation-count ceiling.
${CHECKPOINT_NOTE}

  --frames DIR|VIDEO     frames to use (first N+2)         default ../shared/data/tum_fr3_long_office/rgb_1hz
  --queries N            query frames per run                                 default 6
  --rounds N             rounds (cached and naive each)                        default 3
  --seq                  also decode against the previous frame (3 views per query)
  --res 224|512          input size                                            default 224
  --threads N            onnxruntime-node threads                              default: all cores
  --checkpoint FILE      a full-size checkpoint instead of the random one
  --json                 print one JSON object`;

export const BENCH_FULL_SIZE_USAGE = `reloc3r bench full-size [options]

The full-size model end to end, one process per row: onnxruntime-node (byte ranges, 1 and 2 threads, fp32 and
fp16 files), export-onnx files loaded by path (fp32, fp16), and headless Chromium WASM (weights by URL and by
Range requests, fp32 and fp16). Session create, first and second pair, peak memory, output agreement; prints
markdown. Its checkpoint is the random one in name order (unlike the key list) plus its fp16 conversion, in
--dir. Chromium rows need ~4-5 GB.

  --dir DIR              where the checkpoints and exports go                  default $RELOC3R_BENCH_DIR
  --out FILE.md          also write the markdown there
  --skip-browser         only the Node rows
  --only REGEX           only rows whose label matches (the first row always runs: the reference)`;

export const BENCH_MEMORY_USAGE = `reloc3r bench memory [options]

Peak memory (VmHWM) and RSS after reading the file, creating the sessions and running one 224x224 pair, for one
configuration per process; prints one JSON line. Linux only.
${CHECKPOINT_NOTE}

  --runtime node|web             onnxruntime-node CPU or onnxruntime-web WASM in Node     default node
  --layout ranges|whole-file     external data per session, or the whole file             default ranges
  --weights-as bytes|path|reader the file in memory, its path (ORT reads it; onnxruntime-node: each graph
                                 written to a temp folder beside a hard link to it, as the CLI loads), or a
                                 byte source                                               default bytes
  --dtype fp32|fp16|q8           the random checkpoint or its fp16 / int8 copy (made once)    default fp32
  --checkpoint FILE              a full-size checkpoint instead of the random one`;

export const BENCH_VISLOC_USAGE = `reloc3r bench visloc [options]          (npm run bench:visloc -- [options])

Visual localization per query (the paper's top-K protocol), split into built-in retrieval, the query's
encoder pass, the K decoder passes and the motion averaging, for K = 2, 5, 10. Database: the 17 posed TUM
fr3 rgb_1hz frames of ../shared/data, encoded once up front; queries: the first N of them, each against the
others. Images are decoded and preprocessed before timing. K values interleave within each round (order
alternating per round); medians over queries x rounds. Writes results/bench-visloc-<date>[-small][-web].md
and .json and prints the markdown.
${CHECKPOINT_NOTE}

  --small                the golden small model instead (../shared/golden/reloc3r-small: the overheads,
                         not the network's cost; seconds, not minutes)
  --res 224|512          input size                                            default 224
  --queries N            query images                                          default 3
  --rounds N             rounds (every query at every K each round)            default 2
  --runtime node|web     onnxruntime-node CPU, or onnxruntime-web WASM in Node default node
  --threads N            intra-op threads                                      default: the runtime's
  --checkpoint FILE      a full-size checkpoint instead of the random one
  --out DIR              where to write the results                            default results/
  --no-write             print only
  --json                 print the JSON report instead of the markdown`;

export const BENCH_Q8_DEVIATION_USAGE = `reloc3r bench q8-deviation --model FILE [options]

How far the int8 (q8) weights move the pose from fp32: converts the checkpoint to q8 (streaming, into a temp
folder), runs the golden reloc3r-small input tensors through both (one model loaded at a time) and prints per
case the rotation and translation-direction angles between fp32 and q8 for both heads, in degrees. Any
checkpoint with patch size 16 (the golden small model, the random full-size one); a config.json beside it gives
the architecture. Random or small weights say nothing certain about trained ones.

  --model FILE           the fp32 checkpoint (required)
  --runtime node|web     onnxruntime-node CPU or onnxruntime-web WASM in Node        default node
  --threads N            threads                                                    default: the runtime's
  --cases LIST           golden cases, comma-separated                              default all
  --rounds N             also time the first case's whole pair, fp32 and q8 both loaded, N alternating rounds
  --json                 print one JSON object`;

export const BENCH_INT8_MATMUL_USAGE = `reloc3r bench int8-matmul [options]

A chain of ViT-L MLP matmuls ([N x 1024] x [1024 x 4096], then back), built four ways and timed in alternating
rounds: fp32 Gemm, com.microsoft DynamicQuantizeMatMul, DynamicQuantizeLinear + MatMulInteger + scale, and
weight-only QDQ. Prints the median ms, GFLOP/s (fp32-equivalent), the speed vs fp32 and each form's error.

  --tokens N             rows of the activations (196 = one 224 image)              default 196
  --pairs N              MLP pairs in the chain                                      default 2
  --rounds N             timed rounds                                                default 5
  --threads N            threads                                                     default 1
  --runtime web|node     onnxruntime-web WASM in Node or onnxruntime-node CPU        default web`;

export const BENCH_INT8_OPS_USAGE = `reloc3r bench int8-ops [options]

Where the time goes, fp32 vs int8 (q8), per op type: one encoder block and one decoder block (both views) + the
pose head of the full-size architecture (random checkpoint and its q8 copy), in onnxruntime-web WASM in Node,
each graph in its own process with ORT's profiler on. Prints per op type the kernel ms of each block and an
estimate for the whole pair (2 x 24 encoder blocks + 12 decoder blocks + head), and each graph's process CPU time
per run (min; with 1 thread it is the work done, not inflated by other jobs).

  --res LIST             224 and/or 512 (512x384)                                   default 224,512
  --runs N               timed runs after one warm-up                               default 5
  --threads N            WASM threads                                               default 1
  --out FILE.md          also write the tables there`;

export const BENCH_FOOTPRINT_USAGE = `reloc3r bench footprint [options]

Footprint and start time of the full-size model in Chromium WASM, one way of loading it per variant: for each,
onnxruntime-node CPU creates its sessions and runs one 224 pair (own process), then a fresh headless Chromium does
the same on the app's bench page; prints session creation, pair time, their ratios to onnxruntime-node, the
Chromium process tree's peak PSS and Node's peak RSS, and session creation by step (weights read, each ORT
InferenceSession.create, our JS between them). One process at a time; Chromium needs up to ~5 GB.
Its random checkpoints (fp32, fp16, q8) go into --dir.

  --variants LIST   NAME[@fp16|@q8],...: url-whole-file, ranges, ranges-prepack, ranges-no-prepack,
                    ranges-arena, ranges-basic-opt, ranges-split2, ranges-split3 (encoder as 2 or 3
                    sessions), ranges-split2-jsep / ranges-split2-cpu (on onnxruntime-web's default JSEP
                    build / its CPU-only build), opfs-split2-cpu-basic / -noopt (OPFS, CPU-only
                    build, graph optimisation 'basic' / disabled), opfs-split2-cpu-noprepare (ORT not
                    started ahead of the first session), opfs-split2-jsep / opfs-split2-cpu
                    (Chromium reads the file from OPFS, as the app its cache: copied once per run into
                    a profile in --dir/chromium-profile, removed at the end); on-demand /
                    on-demand-split2 / -split2-jsep / on-demand-arena (ORT reads each tensor as it creates a session,
                    the app's path; the ranges* variants stage each session's ranges in JS buffers
                    first, the earlier path)
                                                            default url-whole-file,ranges,ranges@q8
  --source S        opfs | url: every variant reads the file from an OPFS copy / by Range requests
                    (unset: each variant's own)
  --probe           also Chromium's PSS per process type at its peak and after each session and pair,
                    with the wasm heap's size and residency
  --pair512         also one 512x384 pair after the 224 one (as npm run bench runs both)
  --node-web        also onnxruntime-web WASM in Node per variant (its own process)
  --ort-log DIR     keep ORT's verbose log of each Chromium session creation there, one file per variant
                    (timestamps in ms since the creation began; verbose logging itself slows it)
  --threads N       WASM and onnxruntime-node threads                         default 2
  --dir DIR         where the checkpoints go                                  default <tmp>/reloc3r-footprint
  --out FILE.md     also write the markdown (with the raw JSON) there`;
