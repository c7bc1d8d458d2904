/**
 * "Why here?": how motion averaging placed one localized camera, for any mode. The rotation each database view
 * predicts for it (angle and axis in the world), how far apart they are and from the median (a free confidence
 * signal, like the pair mode's head disagreement), the rays from each database camera along its predicted
 * direction with the least-squares centre's distance to each, and the conditioning of the ray system next to
 * the degeneracy threshold, with the reason in plain words; with robust averaging, which views were inliers.
 * The mode feeds it a ViewsExplanation computed from its plain results (render); nothing here runs anything.
 */
import './explain-card.css';
import { rotationAngleDeg } from '../../src/geometry/metrics.ts';
import { ROTATION_DISAGREEMENT_DEG } from '../../src/geometry/motion-diagnostics.ts';
import { rotationAxis } from '../../src/geometry/pose-summary.ts';
import { h, setChildren, setText, show, uniqueId } from '../ui/dom.ts';
import { formatFixed, formatVector } from '../ui/format.ts';
import type { ViewsExplanation } from './view-explanation.ts';

export interface ExplainCardOptions {
  heading: string;
  testId: string;
  /** Shown while nothing is selected (or the selection has no explanation). */
  emptyText: string;
  /** The world frame and its units, e.g. "world = keyframe A’s camera; units of the keyframe baseline". */
  world: { frame: string; units: string };
  /** Label of the "draw it in 3D" checkbox (unique per page: each mode has its own). */
  toggleLabel: string;
  onToggle(on: boolean): void;
  /** Controls placed in the card's head next to the toggle (e.g. a picker of what to explain). */
  tools?: HTMLElement[];
}

export interface ExplainCard {
  element: HTMLElement;
  /** Shows an explanation (null: the empty text) and what it is of; the same object again does nothing. */
  render(e: ViewsExplanation | null, subject?: string): void;
  /** The "draw it in 3D" checkbox's state. */
  setShowInScene(on: boolean): void;
}

const hex = (c: number): string => `#${c.toString(16).padStart(6, '0')}`;
const deg = (x: number): string => `${formatFixed(x, 3)}°`;

function swatch(color: number): HTMLElement {
  return h('i', { class: 'swatch', style: `background:${hex(color)}`, 'aria-hidden': 'true' });
}

function used(e: ViewsExplanation, view: number): HTMLElement | null {
  if (!e.robust) return null;
  const inlier = e.inliers.includes(view);
  return h('td', { class: inlier ? '' : 'bad', 'data-testid': 'explain-inlier' }, inlier ? 'inlier' : 'left out');
}

function axisAngle(R: number[][]): HTMLElement[] {
  return [h('span', {}, deg(rotationAngleDeg(R))), h('span', {}, ` about ${formatVector(rotationAxis(R))}`)];
}

function rotationTable(e: ViewsExplanation, world: string): HTMLElement {
  const head = h(
    'tr',
    {},
    h('th', { scope: 'col' }, 'Rotation predicted from'),
    h('th', { scope: 'col' }, 'camToWorld rotation (angle about unit axis, world)'),
    ...e.views.map((v) => h('th', { scope: 'col' }, `to ${v.tag ?? v.label}`)),
    h('th', { scope: 'col' }, 'to the median'),
    e.robust ? h('th', { scope: 'col' }, 'robust') : null,
  );
  const rows = e.views.map((v, i) =>
    h(
      'tr',
      { 'data-testid': 'explain-rotation' },
      h('th', { scope: 'row' }, swatch(v.color), v.tag ? `${v.tag} ${v.label}` : v.label),
      h('td', { class: 'mono axis-angle' }, ...axisAngle(e.rotationCandidates[i])),
      ...e.candidateAnglesDeg[i].map((a, j) => h('td', { class: 'num' }, i === j ? '—' : deg(a))),
      h(
        'td',
        { class: 'num', 'data-testid': 'explain-to-median', 'data-value': String(e.candidateToAverageDeg[i]) },
        deg(e.candidateToAverageDeg[i]),
      ),
      used(e, i),
    ),
  );
  const median = h(
    'tr',
    { class: 'median' },
    h('th', { scope: 'row' }, e.robust ? 'median of the inliers (the result)' : 'median (the result)'),
    h('td', { class: 'mono axis-angle', 'data-testid': 'explain-median' }, ...axisAngle(e.camToWorld)),
    h('td', { colspan: String(e.views.length + 1 + (e.robust ? 1 : 0)) }),
  );
  return h(
    'table',
    { class: 'numbers', 'data-testid': 'explain-rotations' },
    h(
      'caption',
      {},
      `Rotation candidates R_db · R_dbFromQuery (${world}) and the angles between them, degrees; the result is ` +
        'their element-wise quaternion median',
    ),
    h('thead', {}, head),
    h('tbody', {}, ...rows, median),
  );
}

function rayTable(e: ViewsExplanation, world: { frame: string; units: string }): HTMLElement {
  const rows = e.rays.map((r) => {
    const v = e.views[r.view];
    return h(
      'tr',
      { 'data-testid': 'explain-ray', class: r.inlier ? '' : 'outlier' },
      h('th', { scope: 'row' }, swatch(v.color), v.label),
      h('td', { class: 'mono', 'data-value': JSON.stringify(r.origin) }, formatVector(r.origin)),
      h('td', { class: 'mono', 'data-value': JSON.stringify(r.direction) }, formatVector(r.direction)),
      h(
        'td',
        { class: 'num', 'data-testid': 'explain-distance', 'data-value': String(r.distanceToCentre) },
        formatFixed(r.distanceToCentre, 4),
      ),
      used(e, r.view),
    );
  });
  return h(
    'table',
    { class: 'numbers', 'data-testid': 'explain-rays' },
    h('caption', {}, `Rays in the world frame (${world.frame}; ${world.units})`),
    h(
      'thead',
      {},
      h(
        'tr',
        {},
        h('th', { scope: 'col' }, 'From'),
        h('th', { scope: 'col' }, 'origin = database camera centre'),
        h('th', { scope: 'col' }, 'direction towards the query (unit)'),
        h('th', { scope: 'col' }, 'distance to the centre'),
        e.robust ? h('th', { scope: 'col' }, 'robust') : null,
      ),
    ),
    h('tbody', {}, ...rows),
  );
}

export function explainCard(o: ExplainCardOptions): ExplainCard {
  const headingId = uniqueId('explain-heading');
  const toggleId = uniqueId('show-motion');
  const toggle = h('input', { id: toggleId, type: 'checkbox', onchange: () => o.onToggle(toggle.checked) });
  const empty = h('p', { class: 'hint' }, o.emptyText);
  const subjectLine = h('p', { class: 'subject', 'data-testid': 'explain-subject' });
  const verdict = h('p', { class: 'verdict', role: 'status', 'data-testid': 'explain-verdict' });
  const conditioning = h('p', { class: 'mono', 'data-testid': 'explain-conditioning' });
  const meter = h('meter', { min: '0', max: '0.5', optimum: '0.5', 'aria-label': 'Conditioning s_min/s_max' });
  const robustNote = h('p', { class: 'note', 'data-testid': 'explain-robust' });
  const disagreement = h('p', { class: 'note', 'data-testid': 'explain-disagreement' });
  const centre = h('p', { class: 'mono', 'data-testid': 'explain-centre' });
  const tables = h('div', { class: 'explain-tables' });
  const body = h(
    'div',
    {},
    subjectLine,
    verdict,
    h('div', { class: 'meter-row' }, meter, conditioning),
    centre,
    robustNote,
    disagreement,
    tables,
  );

  let shown: ViewsExplanation | null | undefined;
  const render = (e: ViewsExplanation | null, subject = ''): void => {
    if (e === shown) return;
    shown = e;
    show(empty, e === null);
    show(body, e !== null);
    if (!e) return;
    show(subjectLine, subject !== '');
    setText(subjectLine, subject);
    setText(verdict, e.explanation);
    verdict.classList.toggle('bad', e.degenerate);
    meter.low = e.degenerateBelow;
    meter.value = Math.min(0.5, e.conditioning);
    setText(
      conditioning,
      `conditioning s_min/s_max = ${formatFixed(e.conditioning, 4)} (unitless; flagged below ` +
        `${formatFixed(e.degenerateBelow, 4)}, i.e. rays crossing under 5°): ` +
        (e.degenerate ? 'DEGENERATE, the position is unreliable' : 'not degenerate'),
    );
    centre.dataset.value = JSON.stringify(e.centre);
    setText(centre, `least-squares centre (${o.world.frame}; ${o.world.units}) = ${formatVector(e.centre)}`);
    const left = e.views.filter((_, i) => !e.inliers.includes(i)).map((v) => v.label);
    show(robustNote, e.robust);
    setText(
      robustNote,
      left.length
        ? `Robust averaging kept ${e.inliers.length} of ${e.views.length} views; left out: ${left.join(', ')} ` +
            '(dashed in 3D; their distances are to the inliers’ centre).'
        : `Robust averaging kept all ${e.views.length} views.`,
    );
    setText(
      disagreement,
      e.rotationsDisagree
        ? `The rotation candidates used disagree by up to ${deg(e.maxCandidateAngleDeg)} (more than ` +
            `${ROTATION_DISAGREEMENT_DEG}°): at least one head is off; the median picks between them.`
        : `The rotation candidates used agree within ${deg(e.maxCandidateAngleDeg)}.`,
    );
    disagreement.classList.toggle('bad', e.rotationsDisagree);
    setChildren(tables, rotationTable(e, o.world.frame), rayTable(e, o.world));
  };

  const element = h(
    'section',
    { class: 'card explain', 'aria-labelledby': headingId, 'data-testid': o.testId },
    h(
      'div',
      { class: 'card-head' },
      h('h2', { id: headingId }, o.heading),
      h('div', { class: 'toolbar' }, ...(o.tools ?? []), toggle, h('label', { for: toggleId }, o.toggleLabel)),
    ),
    empty,
    body,
  );
  render(null);
  return {
    element,
    render,
    setShowInScene: (on) => {
      toggle.checked = on;
    },
  };
}
