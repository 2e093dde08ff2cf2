// Units, bounds and descriptions of request fields, read from the server's OpenAPI document
// (the scenario format's pydantic models), never hard-coded.

import {openApi} from './api.js';
import {fmt} from './dom.js';

function resolve(doc, schema) {
  let s = schema;
  for (let i = 0; i < 20 && s; i++) {
    if (s.$ref) { s = doc.components.schemas[s.$ref.split('/').pop()]; continue; }
    const options = s.anyOf || s.oneOf;
    if (options) {
      const concrete = options.find((o) => o.type !== 'null');
      if (concrete && concrete !== s) { s = {...s, anyOf: undefined, oneOf: undefined, ...concrete, nullable: true}; continue; }
    }
    if (s.allOf && s.allOf.length === 1) { s = {...s, allOf: undefined, ...s.allOf[0]}; continue; }
    break;
  }
  return s;
}

function describe(schema, outer = {}) {
  const description = outer.description || schema.description || '';
  let unit = schema.unit || outer.unit;
  if (!unit) {
    const m = /\[([^\]]+)\]\s*$/.exec(description);
    unit = m ? m[1] : '';
  }
  return {
    type: schema.type, enum: schema.enum, unit, nullable: !!schema.nullable,
    description: description.replace(/\s*\[[^\]]+\]\s*$/, ''),
    minimum: schema.minimum, maximum: schema.maximum,
    exclusiveMinimum: schema.exclusiveMinimum, exclusiveMaximum: schema.exclusiveMaximum,
    default: outer.default ?? schema.default,
  };
}

/** Field info of a dotted scenario path (e.g. 'operating.omega_L'), or null if unknown. */
export async function scenarioField(path) {
  const doc = await openApi();
  return fieldIn(doc, doc.components.schemas.Scenario, path.split('.'));
}

/** Field info of a top-level property of a request model (e.g. CampbellRequest.eta). */
export async function requestField(model, property) {
  const doc = await openApi();
  return fieldIn(doc, doc.components.schemas[model], [property]);
}

function fieldIn(doc, root, parts) {
  let schema = resolve(doc, root);
  let outer = {};
  for (const part of parts) {
    const prop = schema?.properties?.[part];
    if (!prop) return null;
    outer = prop;
    schema = resolve(doc, prop);
  }
  return describe(schema, outer);
}

/** 'lo < · ≤ hi' style text of a field's bounds. */
export function boundsText(info) {
  if (!info) return '';
  const lo = info.exclusiveMinimum !== undefined ? `${fmt(info.exclusiveMinimum)} <` : info.minimum !== undefined ? `${fmt(info.minimum)} ≤` : '';
  const hi = info.exclusiveMaximum !== undefined ? `< ${fmt(info.exclusiveMaximum)}` : info.maximum !== undefined ? `≤ ${fmt(info.maximum)}` : '';
  return lo || hi ? `${lo} value ${hi}`.trim() : '';
}

/** Maximum allowed value of a query parameter of an operation (e.g. max_points of /channels). */
export async function queryMaximum(pathSuffix, name) {
  const doc = await openApi();
  for (const [path, ops] of Object.entries(doc.paths)) {
    if (!path.endsWith(pathSuffix)) continue;
    for (const op of Object.values(ops)) {
      const p = (op.parameters || []).find((q) => q.name === name);
      if (p) return resolve(doc, p.schema).maximum;
    }
  }
  return undefined;
}

/** The allowed values (enum) of a query parameter of an operation, e.g. ('/spectrum', 'channel'). */
export async function queryEnum(pathSuffix, name) {
  const doc = await openApi();
  for (const [path, ops] of Object.entries(doc.paths)) {
    if (!path.endsWith(pathSuffix)) continue;
    for (const op of Object.values(ops)) {
      const p = (op.parameters || []).find((q) => q.name === name);
      if (p) return resolve(doc, p.schema).enum || [];
    }
  }
  return [];
}
