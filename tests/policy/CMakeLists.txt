# policy tests (filled in by the policy issue).
