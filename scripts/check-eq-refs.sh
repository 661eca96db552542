#!/usr/bin/env bash
# Checks that comments and docs spell references to the paper's equations as (eq. N), one
# equation per "eq." (CONTRIBUTING.md), so that grep 'eq. 21' finds every place that implements
# or tests eq. 21. Exits 1 and lists file:line: text for every old spelling it detects:
#   - a slash or range after one number:   eq.<sp>16/18, eq.<sp>16-18, eq.<sp>1<en dash>3
#   - a list under one "eq.":              eq.<sp>19, 20 / eq.<sp>13 and 15
#   - the plural, no space, capitals:      eqs.  eq.21  Eq.<sp>9  Equation (29)
#   - a bare number in parentheses after bound/law/set/condition/equation/eq/target/update/
#     rule/cost/plant/definition/term/expansion (optionally plural):  bound (21)
# Usage: scripts/check-eq-refs.sh [--dump] [FILE...]
#   Without FILE, scans the files git knows or would add (tracked and untracked, not ignored;
#   without git, every file) outside tests/fuzz/corpus, build/ and runs/. --dump prints the
#   scanned text instead of checking it.
#
# Scope and the heuristics' limits:
#   - .md files: every line. This script itself is not scanned (its header names the patterns).
#   - C++ (.h, .cc, .h.in, .hpp, .cpp): only // and /* */ comments. A tokenizer skips string
#     literals ("..." with escapes, R"delim(...)delim" raw strings), character literals and
#     digit separators (1'000), so a // or an old spelling inside a string is not reported.
#     It does not run the preprocessor: a line continued with a backslash after // is not
#     treated as comment, and text in #if 0 blocks is code to it.
#   - CMake, shell (.sh and files starting with a bash/sh shebang) and YAML: the text after the
#     first # that starts the line or follows whitespace and is outside '...' and "..." counted
#     on that line only. So ${#a[@]} and $# are not comments, quotes spanning lines, CMake
#     bracket comments and here-documents are not understood (a here-document's lines are
#     scanned like script lines).
#   - Only one line at a time: "bound" at the end of a line and "(21)" on the next is missed.
#     A bare "(21)" after any other word is not reported, nor is a bare "eq. 21" without
#     parentheses (both are legal in some sentences); review those by eye.
set -euo pipefail
cd "$(dirname "$0")/.."
exec perl -e '
use strict;
use warnings;
$| = 1;
my $dump = 0;
if (@ARGV && $ARGV[0] eq "--dump") { $dump = 1; shift @ARGV; }
my @files = @ARGV;
if (!@files) {
  my $list = -d ".git" || -f ".git" ? `git ls-files --cached --others --exclude-standard 2>/dev/null` : "";
  $list = `find . -type f -not -path "./.git/*" | sed "s|^\\./||"` if $list eq "";
  @files = grep { !m{^(tests/fuzz/corpus/|build/|runs/)} && $_ ne "scripts/check-eq-refs.sh" }
           split /\n/, $list;
}

sub kind {
  my ($f) = @_;
  return "md" if $f =~ /\.md$/;
  return "cxx" if $f =~ /\.(h|cc|hpp|cpp|h\.in)$/;
  return "hash" if $f =~ /(^|\/)CMakeLists\.txt$|\.(cmake|sh|ya?ml)$/;
  if (open my $fh, "<", $f) {
    my $first = <$fh> // "";
    close $fh;
    return "hash" if $first =~ /^#!.*\b(ba)?sh\b/;
  }
  return "";
}

# C++: returns [line, text] for each line of comment text.
sub cxx_comments {
  my ($src) = @_;
  my @out;
  my $line = 1;
  pos($src) = 0;
  while (pos($src) < length $src) {
    my $start = pos($src);
    my $comment;
    if ($src =~ /\G(?:u8|u|U|L)?R"([^()\\\s]{0,16})\(.*?\)\1"/gcs) {
    } elsif ($src =~ /\G\/\/([^\n]*)/gc) { $comment = $1;
    } elsif ($src =~ /\G\/\*(.*?)(?:\*\/|\z)/gcs) { $comment = $1;
    } elsif ($src =~ /\G"(?:[^"\\\n]|\\.)*"?/gc) {
    } elsif ($src =~ /\G\x27(?:[^\x27\\\n]|\\.)*\x27?/gc) {
    } elsif ($src =~ /\G[A-Za-z_][A-Za-z_0-9]*/gc) {
    } elsif ($src =~ /\G\.?[0-9](?:[eEpP][+-]|\x27[0-9A-Za-z_]|[0-9A-Za-z_.])*/gc) {
    } else { $src =~ /\G./gcs; }
    my $text = substr($src, $start, pos($src) - $start);
    if (defined $comment) {
      my $l = $line;
      push @out, [$l++, $_] for split /\n/, $comment, -1;
    }
    $line += ($text =~ tr/\n//);
  }
  return @out;
}

# CMake, shell, YAML: the text after the first unquoted # that starts a word.
sub hash_comments {
  my ($src) = @_;
  my @out;
  my $n = 0;
  for my $l (split /\n/, $src, -1) {
    $n++;
    my ($sq, $dq) = (0, 0);
    for (my $i = 0; $i < length $l; $i++) {
      my $c = substr($l, $i, 1);
      if ($c eq "\\" && !$sq) { $i++; next; }
      if ($c eq "\x27" && !$dq) { $sq = !$sq; next; }
      if ($c eq "\"" && !$sq) { $dq = !$dq; next; }
      if ($c eq "#" && !$sq && !$dq && ($i == 0 || substr($l, $i - 1, 1) =~ /\s/)) {
        push @out, [$n, substr($l, $i + 1)];
        last;
      }
    }
  }
  return @out;
}

my $words = qr/bound|law|set|condition|equation|eq|target|update|rule|cost|plant|definition|term|expansion/i;
my $dash = qr{(?:/|-|\xE2\x80\x93|\xE2\x80\x94)};
my @patterns = (
  qr/\b[Ee]q\. ?[0-9]+ ?$dash ?[0-9]/,
  qr/\beq\. ?[0-9]+(?:, ?| and | or | to )[0-9]+\b(?!\.[0-9])/i,
  qr/\beqs\./i,
  qr/\beq\.[0-9]/i,
  qr/\bEq\. ?[0-9]/,
  qr/\bequation \(?[0-9]/i,
  qr/\b(?:$words)s?\s*\([1-9][0-9]?\)/,
);

my $bad = 0;
for my $f (@files) {
  my $k = kind($f);
  next if $k eq "" || !-f $f;
  open my $fh, "<:raw", $f or die "check-eq-refs: cannot read $f: $!\n";
  my $src = do { local $/; <$fh> };
  close $fh;
  my @lines = $k eq "cxx" ? cxx_comments($src)
            : $k eq "hash" ? hash_comments($src)
            : do { my $n = 0; map { [++$n, $_] } split /\n/, $src, -1 };
  for my $e (@lines) {
    my ($n, $t) = @$e;
    if ($dump) { print "$f:$n: $t\n" if $t =~ /\S/; next; }
    if (grep { $t =~ $_ } @patterns) {
      $t =~ s/^\s+//;
      print "$f:$n: $t\n";
      $bad = 1;
    }
  }
}
if ($bad) {
  print STDERR "check-eq-refs: write each equation reference as (eq. N), one equation per eq. (CONTRIBUTING.md)\n";
}
exit $bad;
' -- "$@"
