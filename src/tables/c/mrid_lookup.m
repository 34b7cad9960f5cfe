function [I, code] = mrid_lookup(C, D, f, v, accelerating)
%MRID_LOOKUP Current [A] for the force demand f [N] at velocity v [mm/s].
%   C = load('CurrentLookup.mat'); D = load('DataLookup.mat');
%   I = mrid_lookup(C, D, f, v, a > 0)
%   [I, code] = mrid_lookup(...) also gives each demand's saturation code:
%   0 achieved, 1 below every achievable force, 2 above every achievable force.
%
%   Where the four inverse cells around (v, f) are achieved (mask
%   C.Ia_saturation / C.Id_saturation == 0) this is the seed's call,
%   interp2(Fia, via, Ia, f, v). Next to saturation, mixing a saturated
%   current with achieved ones would be wrong, so there the forward table's
%   column at v is inverted exactly: the smallest current that gives f, else
%   the current of the closest achievable force (0 A for a demand weaker than
%   the 0 A force or of the wrong sign, the highest current for one stronger).
%   v is clamped to the tables' velocity axis. The same rules as mrid's C and
%   C++ lookups. f and v: arrays of one size (or scalars).
if accelerating
  Fi = C.Fia; vi = C.via; Ig = C.Ia; S = C.Ia_saturation; Fq = D.Fqa;
else
  Fi = C.Fid; vi = C.vid; Ig = C.Id; S = C.Id_saturation; Fq = D.Fqd;
end
iq = D.iq(:, 1);
if isscalar(v), v = v * ones(size(f)); end
if isscalar(f), f = f * ones(size(v)); end
I = zeros(size(f));
code = zeros(size(f));
nv = numel(vi);
nf = numel(Fi);
for n = 1:numel(f)
  vn = min(max(v(n), vi(1)), vi(end));
  fn = f(n);
  j = min(find(vi <= vn, 1, 'last'), nv - 1);
  if fn >= Fi(1) && fn <= Fi(end)
    k = min(find(Fi <= fn, 1, 'last'), nf - 1);
    cells = S(j:j + 1, k:k + 1);
    if all(cells(:) == 0)
      I(n) = interp2(Fi, vi, Ig, fn, vn);
      continue;
    end
  end
  w = (vn - vi(j)) / (vi(j + 1) - vi(j));
  g = (1 - w) * Fq(:, j) + w * Fq(:, j + 1) - fn;
  m = find(g(1:end - 1) == 0 | (g(1:end - 1) < 0) ~= (g(2:end) < 0) | g(2:end) == 0, 1);
  if ~isempty(m)
    if g(m) == 0
      I(n) = iq(m);
    else
      I(n) = iq(m) + (iq(m + 1) - iq(m)) * g(m) / (g(m) - g(m + 1));
    end
  else
    [~, b] = min(abs(g));
    I(n) = iq(b);
    code(n) = 1 + (g(b) <= 0);
  end
end
end
