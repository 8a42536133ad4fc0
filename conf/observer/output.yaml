# Output feedback: Levant's robust exact differentiator (docs/model.md §4, eq. 9).
# The paper gives no L; docs/model.md §7 notes the loop's stability depends on it.
# discretization "taylor" (Livne & Levant 2014) is the default; "euler" is plain Euler.
feedback: output
L: 1000.0
lambdas: [1.1, 1.5, 2.0]
discretization: taylor
