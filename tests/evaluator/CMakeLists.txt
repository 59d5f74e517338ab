# evaluator tests (filled in by the evaluator issue).
