/**
 * A small ONNX graph builder over onnx-proto (protobufjs static schema): nodes with auto-named outputs,
 * small embedded constants, initializers as EXTERNAL data (location/offset/length), and ModelProto encoding.
 * Knows nothing about Reloc3r.
 */
import onnxProto from 'onnx-proto';
import { float16Bits } from '../../checkpoint/float16.ts';

const { onnx } = onnxProto;

/** ONNX element types used here (TensorProto.DataType values). */
export const ElemType = {
  FLOAT: 1,
  UINT8: 2,
  INT8: 3,
  INT32: 6,
  INT64: 7,
  FLOAT16: 10,
  BFLOAT16: 16,
} as const;
export type ElemType = (typeof ElemType)[keyof typeof ElemType];

/** Float attribute (plain numbers are int attributes). */
export interface FloatAttr {
  readonly float: number;
}
export type AttrValue = number | readonly number[] | string | FloatAttr;
export const float = (v: number): FloatAttr => ({ float: v });

/** A dimension: a fixed size or a symbolic name (dynamic). */
export type Dim = number | string;

export interface ExternalLocation {
  /** Must equal the `path` of an externalData entry given to the session. */
  location: string;
  offset: number;
  length: number;
}

type AttributeProto = InstanceType<typeof onnx.AttributeProto>;
type NodeProto = InstanceType<typeof onnx.NodeProto>;
type TensorProto = InstanceType<typeof onnx.TensorProto>;
type ValueInfoProto = InstanceType<typeof onnx.ValueInfoProto>;

function attribute(name: string, value: AttrValue): AttributeProto {
  const T = onnx.AttributeProto.AttributeType;
  if (typeof value === 'string') {
    return onnx.AttributeProto.create({ name, type: T.STRING, s: new TextEncoder().encode(value) });
  }
  if (typeof value === 'number') {
    if (!Number.isInteger(value)) throw new Error(`attribute ${name}: ${value} is not an integer (use float())`);
    return onnx.AttributeProto.create({ name, type: T.INT, i: value });
  }
  if (Array.isArray(value)) {
    const ints = value as readonly number[];
    if (!ints.every(Number.isInteger)) throw new Error(`attribute ${name}: ints must be integers`);
    return onnx.AttributeProto.create({ name, type: T.INTS, ints: [...ints] });
  }
  return onnx.AttributeProto.create({ name, type: T.FLOAT, f: (value as FloatAttr).float });
}

function valueInfo(name: string, elemType: ElemType, shape: readonly Dim[]): ValueInfoProto {
  return onnx.ValueInfoProto.create({
    name,
    type: {
      tensorType: {
        elemType,
        shape: { dim: shape.map((d) => (typeof d === 'number' ? { dimValue: d } : { dimParam: d })) },
      },
    },
  });
}

export class OnnxGraphBuilder {
  private readonly nodes: NodeProto[] = [];
  private readonly initializers: TensorProto[] = [];
  private readonly inputs: ValueInfoProto[] = [];
  private readonly outputs: ValueInfoProto[] = [];
  private readonly names = new Set<string>();
  private readonly constCache = new Map<string, string>();
  /** Non-default op domains used (e.g. com.microsoft), imported at version 1. */
  private readonly domains = new Set<string>();
  private counter = 0;
  private scopes: string[] = [];

  constructor(
    readonly graphName: string,
    readonly opset = 20,
  ) {}

  /** Runs `fn` with node/value names prefixed by `name/` (readable graphs in Netron and ORT logs). */
  scope<T>(name: string, fn: () => T): T {
    this.scopes.push(name);
    try {
      return fn();
    } finally {
      this.scopes.pop();
    }
  }

  private fresh(hint: string): string {
    const base = [...this.scopes, hint].join('/');
    let name = base;
    while (this.names.has(name)) name = `${base}_${++this.counter}`;
    this.names.add(name);
    return name;
  }

  input(name: string, elemType: ElemType, shape: readonly Dim[]): string {
    if (this.names.has(name)) throw new Error(`duplicate value name ${name}`);
    this.names.add(name);
    this.inputs.push(valueInfo(name, elemType, shape));
    return name;
  }

  /** Declares `value` as a graph output called `name` (an Identity is added when the names differ). */
  output(value: string, name: string, elemType: ElemType, shape: readonly Dim[]): void {
    if (value !== name) {
      if (this.names.has(name)) throw new Error(`duplicate value name ${name}`);
      this.names.add(name);
      this.nodes.push(
        onnx.NodeProto.create({ opType: 'Identity', input: [value], output: [name], name: `${name}/Identity` }),
      );
    }
    this.outputs.push(valueInfo(name, elemType, shape));
  }

  /** Adds a node; returns its output names (`outputs` of them, auto-named). */
  nodeN(
    op: string,
    inputs: readonly string[],
    outputs: number,
    attrs: Record<string, AttrValue> = {},
    domain = '',
  ): string[] {
    const outs = Array.from({ length: outputs }, (_, i) => this.fresh(outputs === 1 ? op : `${op}_${i}`));
    if (domain) this.domains.add(domain);
    this.nodes.push(
      onnx.NodeProto.create({
        opType: op,
        domain,
        name: `${outs[0]}/node`,
        input: [...inputs],
        output: outs,
        attribute: Object.entries(attrs).map(([k, v]) => attribute(k, v)),
      }),
    );
    return outs;
  }

  node(op: string, inputs: readonly string[], attrs: Record<string, AttrValue> = {}, domain = ''): string {
    return this.nodeN(op, inputs, 1, attrs, domain)[0];
  }

  /** A small embedded int64 constant (shapes, axes, indices); deduplicated. */
  int64s(values: readonly number[], dims: readonly number[] = [values.length]): string {
    return this.embedded('i64', values, dims, (name) =>
      onnx.TensorProto.create({ name, dataType: ElemType.INT64, dims: [...dims], int64Data: [...values] }),
    );
  }

  /** A small embedded int32 constant; deduplicated. */
  int32s(values: readonly number[], dims: readonly number[] = [values.length]): string {
    return this.embedded('i32', values, dims, (name) =>
      onnx.TensorProto.create({ name, dataType: ElemType.INT32, dims: [...dims], int32Data: [...values] }),
    );
  }

  /** A small embedded uint8 constant (values 0..255); deduplicated. */
  uint8s(values: readonly number[], dims: readonly number[] = [values.length]): string {
    return this.embedded('u8', values, dims, (name) =>
      onnx.TensorProto.create({ name, dataType: ElemType.UINT8, dims: [...dims], rawData: Uint8Array.from(values) }),
    );
  }

  /** A small embedded float32 constant; deduplicated. */
  float32s(values: readonly number[], dims: readonly number[] = [values.length]): string {
    return this.embedded('f32', values, dims, (name) =>
      onnx.TensorProto.create({ name, dataType: ElemType.FLOAT, dims: [...dims], floatData: [...values] }),
    );
  }

  /** A small embedded float16 constant (values rounded to half); deduplicated. */
  float16s(values: readonly number[], dims: readonly number[] = [values.length]): string {
    return this.embedded('f16', values, dims, (name) => {
      const raw = new Uint8Array(values.length * 2);
      const view = new DataView(raw.buffer);
      values.forEach((v, i) => view.setUint16(2 * i, float16Bits(v), true));
      return onnx.TensorProto.create({ name, dataType: ElemType.FLOAT16, dims: [...dims], rawData: raw });
    });
  }

  private embedded(
    kind: string,
    values: readonly number[],
    dims: readonly number[],
    make: (name: string) => TensorProto,
  ): string {
    const key = `${kind}:${dims.join('x')}:${values.join(',')}`;
    const hit = this.constCache.get(key);
    if (hit) return hit;
    const saved = this.scopes;
    this.scopes = ['const'];
    const name = this.fresh(kind);
    this.scopes = saved;
    this.initializers.push(make(name));
    this.constCache.set(key, name);
    return name;
  }

  /** An initializer whose bytes live outside the model (straight inside the checkpoint file). */
  externalInitializer(name: string, elemType: ElemType, dims: readonly number[], where: ExternalLocation): string {
    if (this.names.has(name)) throw new Error(`duplicate value name ${name}`);
    this.names.add(name);
    this.initializers.push(
      onnx.TensorProto.create({
        name,
        dataType: elemType,
        dims: [...dims],
        dataLocation: onnx.TensorProto.DataLocation.EXTERNAL,
        externalData: [
          { key: 'location', value: where.location },
          { key: 'offset', value: String(where.offset) },
          { key: 'length', value: String(where.length) },
        ],
      }),
    );
    return name;
  }

  get nodeCount(): number {
    return this.nodes.length;
  }

  /** Serialises a ModelProto (IR 9 = the IR of opset 20). */
  toModelBytes(producer = 'reloc3r-web'): Uint8Array {
    const model = onnx.ModelProto.create({
      irVersion: 9,
      producerName: producer,
      opsetImport: [
        { domain: '', version: this.opset },
        ...[...this.domains].map((domain) => ({ domain, version: 1 })),
      ],
      graph: {
        name: this.graphName,
        node: this.nodes,
        initializer: this.initializers,
        input: this.inputs,
        output: this.outputs,
      },
    });
    return onnx.ModelProto.encode(model).finish();
  }
}
