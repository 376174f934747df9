import { describe, expect, it } from 'vitest';
import { perturbationFromJson } from './collection';
import { fileStem } from './dom';

describe('perturbationFromJson', () => {
  it('reads what Download writes', () => {
    const file = { name: 'Wave', genome: { mode: 'uniform', trees: ['x'] }, text: 'x' };
    expect(perturbationFromJson(JSON.stringify(file))).toEqual(file);
  });

  it.each([
    ['not json', /not JSON/],
    ['[1, 2]', /expected an object/],
    ['{"name": "n"}', /no genome/],
    ['{"genome": {"trees": ["x"]}}', /no mode/],
  ])('says what is wrong with %s', (text, message) => {
    expect(() => perturbationFromJson(text)).toThrow(message);
  });

  it('names a nameless one', () => {
    expect(perturbationFromJson('{"genome": {"mode": "uniform", "trees": ["x"]}}').name).toBe('a perturbation');
  });
});

describe('fileStem', () => {
  it('makes a safe file name of any name', () => {
    expect(fileStem('<img src=x onerror=alert(1)>')).toBe('img-src-x-onerror-alert-1');
    expect(fileStem('Übung 1: Welle')).toBe('Ubung-1-Welle');
    expect(fileStem('///')).toBe('perturbation');
  });
});
