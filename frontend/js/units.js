// The analyst's units, chosen once for the whole dashboard and remembered per browser
// (localStorage).  The API answers in SI (m, rad/s, the amplitude of a sinusoid in m peak);
// every view converts through this module and labels its axes and fields with its unit
// names, so one choice changes every plot, table and fact.  Forces stay N, frequencies Hz,
// phase degrees.
//
// Two displacement quantities, kept apart because analysts read them differently:
//   amplitude - the amplitude of a vibration component (a spectral line, a 1X vector, an orbit
//               axis): m peak from the API, shown pk-pk (twice the peak) in um or mils;
//   position  - an instantaneous or mean displacement (time histories, orbit coordinates,
//               shaft centreline, a gap): m from the API, shown in um, mils or m.

import {fmt} from './dom.js';

const STORAGE_KEY = 'dualrotor.units';
const M_PER_MIL = 25.4e-6;                       // one mil, a thousandth of an inch

/** Displacement systems: the amplitude factor (from m peak) and unit, the position factor (from m) and unit. */
export const DISPLACEMENT_UNITS = {
  um_pk_pk: {label: 'µm pk-pk', amplitude: [2e6, 'µm pk-pk'], position: [1e6, 'µm']},
  mils_pk_pk: {label: 'mils pk-pk', amplitude: [2 / M_PER_MIL, 'mils pk-pk'], position: [1 / M_PER_MIL, 'mils']},
  m_peak: {label: 'm peak', amplitude: [1, 'm peak'], position: [1, 'm']},
};

/** Speeds: the factor from rad/s and the unit. */
export const SPEED_UNITS = {
  rpm: {label: 'rpm', factor: 60 / (2 * Math.PI)},
  rad_s: {label: 'rad/s', factor: 1},
  hz: {label: 'Hz', factor: 1 / (2 * Math.PI)},
};

export const DEFAULT_UNITS = {displacement: 'um_pk_pk', speed: 'rpm'};

export const PHASE_UNIT = 'deg';
export const FREQUENCY_UNIT = 'Hz';

function stored() {
  try { return JSON.parse(localStorage.getItem(STORAGE_KEY) || '{}') || {}; } catch { return {}; }
}

let choice = {...DEFAULT_UNITS, ...stored()};
if (!DISPLACEMENT_UNITS[choice.displacement]) choice.displacement = DEFAULT_UNITS.displacement;
if (!SPEED_UNITS[choice.speed]) choice.speed = DEFAULT_UNITS.speed;

/** The current choice: {displacement, speed} (keys of DISPLACEMENT_UNITS and SPEED_UNITS). */
export const currentUnits = () => ({...choice});

/** Change the choice (either key) and remember it for this browser. */
export function setUnits(change) {
  const next = {...choice, ...change};
  if (!DISPLACEMENT_UNITS[next.displacement]) throw new Error(`unknown displacement unit '${next.displacement}'`);
  if (!SPEED_UNITS[next.speed]) throw new Error(`unknown speed unit '${next.speed}'`);
  choice = next;
  try { localStorage.setItem(STORAGE_KEY, JSON.stringify(choice)); } catch { /* storage off: this page only */ }
}

const scaled = (factor) => (v) => {
  if (Array.isArray(v)) return v.map(scaled(factor));
  return typeof v === 'number' ? v * factor : v;      // null (undefined value) and text pass through
};

/** A conversion: {unit, convert(value or nested array)}; `unit` is the label in brackets. */
const conversion = (factor, unit) => ({unit, convert: scaled(factor)});

/** Vibration amplitudes [m peak] -> the chosen amplitude unit (um or mils pk-pk, or m peak). */
export const amplitude = () => conversion(...DISPLACEMENT_UNITS[choice.displacement].amplitude);

/** Positions [m] (time histories, orbit coordinates, mean positions, gaps) -> um, mils or m. */
export const position = () => conversion(...DISPLACEMENT_UNITS[choice.displacement].position);

/** Speeds [rad/s] -> rpm, rad/s or Hz. */
export const speed = () => conversion(SPEED_UNITS[choice.speed].factor, SPEED_UNITS[choice.speed].label);

/** Angular frequencies [rad/s] of spectral lines -> Hz (frequencies are always Hz). */
export const frequency = () => conversion(1 / (2 * Math.PI), FREQUENCY_UNIT);

const SAME = (unit) => conversion(1, unit);

/**
 * The conversion of a value the API gives with its SI unit and a quantity kind:
 * 'amplitude' | 'position' for 'm', 'speed' | 'frequency' for 'rad/s'; any other unit (N, s,
 * -, deg, Hz) is shown as it is.
 */
export function convertFor(unit, kind) {
  if (unit === 'm') return kind === 'amplitude' ? amplitude() : position();
  if (unit === 'rad/s') return kind === 'frequency' ? frequency() : speed();
  return SAME(unit);
}

/**
 * The kind of a fingerprint key (or any key named like one), from its name or its
 * description: line amplitudes and orbit semi-axes are vibration amplitudes, dominant_omega
 * a frequency; the other m keys (mean, max, RMS) are positions and the other rad/s keys speeds.
 */
export function fingerprintKind(key, description = '') {
  if (/_amp$|\.orbit(_[^.]+)?\.(major|minor)$/.test(key) || /^(amplitude|major|minor|[a-z]+ semi-axis)/i.test(description)) {
    return 'amplitude';
  }
  if (/dominant_omega$/.test(key) || /^frequency/i.test(description)) return 'frequency';
  return null;
}

/** The conversion of a fingerprint key of SI `unit`. */
export const fingerprintConversion = (key, unit, description) => convertFor(unit, fingerprintKind(key, description));

/** `title [unit]`. */
export const titled = (title, unit) => `${title} [${unit}]`;

/** A value with its unit, converted: `fmtIn(amplitude(), 2e-6)` -> '4 µm pk-pk'; '—' when undefined. */
export const fmtIn = (conv, value, digits = 4) =>
  (value === null || value === undefined ? '—' : `${fmt(conv.convert(value), digits)} ${conv.unit}`);
