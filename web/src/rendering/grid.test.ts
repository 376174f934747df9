import { describe, expect, it } from 'vitest';
import { shaderMessage } from './grid';

describe('shaderMessage', () => {
  it('keeps the first error lines without their positions', () => {
    const log = "ERROR: 0:412: 'sb_f9' : no matching overloaded function found\nERROR: 0:412: '=' : cannot convert\nERROR: 0:413: 'x' : more\n";
    expect(shaderMessage(log)).toBe("'sb_f9' : no matching overloaded function found; '=' : cannot convert");
  });

  it('says something for an empty log', () => {
    expect(shaderMessage('\n \n')).toBe('unknown error');
  });
});
