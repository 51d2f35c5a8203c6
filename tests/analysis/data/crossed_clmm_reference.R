# The R numbers of the crossed cumulative link mixed models (issue 22, deliverable 3) pinned in
# crossed_clmm_reference.csv.gz and checked by tests/analysis/test_clmm_crossed_vs_r.py and
# bench/mixed_vs_r.py, on the seeded synthetic studies of tests/analysis/crossed_reference.py
# (balanced and unbalanced, with seeded animation and item shifts). Run from the repository root:
#   python bench/mixed_vs_r.py --write-crossed-studies /tmp/crossed_studies
#   Rscript tests/analysis/data/crossed_clmm_reference.R /tmp/crossed_studies OUT "n12|n24"
#   Rscript tests/analysis/data/crossed_clmm_reference.R /tmp/crossed_studies OUT "n60"
#   cat the OUT csvs (one header) | gzip -9 > tests/analysis/data/crossed_clmm_reference.csv.gz
# R 4.2.2, ordinal 2022.11.16. Two models per study and response, both Laplace (nAGQ = 1: clmm
# allows nAGQ > 1 only for a single grouping factor):
#   Likert:   clmm(y ~ v_cond + a_cond + (1 | participant) + (1 | animation), link = "logit")
#   Godspeed: clmm(y ~ group + (1 | participant) + (1 | item), link = "logit"), per scale, on the
#             item answers (y = the score 1-5 as an ordered factor of the observed levels)
# Writes crossed_clmm_reference.csv (long: study, model, quantity, name, value).
suppressMessages(library(ordinal))
args <- commandArgs(trailingOnly = TRUE)
src <- args[1]; out <- args[2]
pattern <- if (length(args) > 2) args[3] else "."      # which studies (a regular expression)
studies <- grep(pattern, sub("_ratings.csv$", "", list.files(src, "_ratings.csv$")), value = TRUE)
path <- file.path(out, paste0("crossed_clmm_reference_", gsub("[^a-z0-9]", "_", pattern), ".csv"))
rows <- list()
add <- function(study, model, quantity, name, value)
  rows[[length(rows) + 1]] <<- data.frame(study = study, model = model, quantity = quantity,
                                          name = name, value = value)
flush_rows <- function() {     # append each study's rows as it finishes
  if (!length(rows)) return(invisible())
  res <- do.call(rbind, rows)
  res$value <- ifelse(is.na(res$value), NA, sprintf("%.15g", res$value))
  write.table(res, path, sep = ",", row.names = FALSE, qmethod = "double",
              col.names = !file.exists(path), append = file.exists(path))
  rows <<- list()
}
# Tight control: clmm's defaults (gradTol 1e-4 in the inner loop) can stop short of the optimum.
# With more than one random-effect term clmm cannot use ucminf ("using nlminb instead"), so
# nlminb to rel.tol and x.tol 1e-14, and the conditional modes to gradTol 1e-10; where ordinal's
# inner line search cannot reach that, gradTol 1e-6 (recorded as quantity "gradtol"). nlminb
# differentiates clmm's Laplace likelihood numerically, so R's own optimum is reached only to
# about |gradient| 1e-4 (quantity "maxgrad").
cctrl <- function(gt) clmm.control(method = "nlminb", rel.tol = 1e-14, x.tol = 1e-14, eval.max = 1e5,
                                   iter.max = 1e4, gradTol = gt, maxLineIter = 50, maxIter = 1000)
fit_clmm <- function(study, model, formula, data) {
  t0 <- proc.time()[["elapsed"]]
  for (gt in c(1e-10, 1e-6)) {
    m <- tryCatch(clmm(formula, data = data, link = "logit", nAGQ = 1, control = cctrl(gt)),
                  error = function(e) e)
    if (!inherits(m, "error")) break
  }
  if (inherits(m, "error")) { add(study, model, "error", conditionMessage(m), NA); return(invisible()) }
  cs <- coef(summary(m))
  add(study, model, "estimate", rownames(cs), cs[, 1]); add(study, model, "se", rownames(cs), cs[, 2])
  vc <- VarCorr(m)
  for (g in names(vc)) add(study, model, "sd", g, sqrt(as.numeric(vc[[g]])))
  add(study, model, "loglik", "", as.numeric(logLik(m)))
  add(study, model, "maxgrad", "", max(abs(m$gradient)))
  add(study, model, "condH", "", summary(m)$condHess)
  add(study, model, "gradtol", "", gt)
  add(study, model, "seconds", "", proc.time()[["elapsed"]] - t0)
}
for (s in studies) {
  d <- read.csv(file.path(src, paste0(s, "_ratings.csv")))
  d$v_cond <- factor(d$v_cond, levels = c("negative", "neutral", "positive"))
  d$a_cond <- factor(d$a_cond, levels = c("low", "medium", "high"))
  d$participant <- factor(d$participant); d$animation <- factor(d$animation)
  add(s, "data", "rows", "", nrow(d))
  add(s, "data", "sum", "", sum(d$attention + d$emotion))
  for (item in c("attention", "emotion")) {
    d$y <- factor(d[[item]], ordered = TRUE)
    fit_clmm(s, paste0(item, "_crossed"), y ~ v_cond + a_cond + (1 | participant) + (1 | animation), d)
  }
  g <- read.csv(file.path(src, paste0(s, "_godspeed.csv")))
  g$group <- factor(g$group, levels = c("designed_pre", "generated_pre", "designed_post", "generated_post"))
  g$participant <- factor(g$participant); g$item <- factor(g$item)
  add(s, "data", "godspeed_rows", "", nrow(g))
  add(s, "data", "godspeed_sum", "", sum(g$score))
  for (scale in c("anthropomorphism", "animacy")) {
    x <- droplevels(g[g$scale == scale, ])
    x$y <- factor(x$score, levels = sort(unique(x$score)), ordered = TRUE)
    fit_clmm(s, paste0(scale, "_crossed"), y ~ group + (1 | participant) + (1 | item), x)
  }
  flush_rows(); cat(s, "\n")
}
