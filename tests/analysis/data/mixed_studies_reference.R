# The R numbers of tests/analysis/test_mixed_vs_r.py and bench/mixed_vs_r.py (issue 22), on the
# seeded synthetic studies of tests/analysis/mixed_reference.py. Run from the repository root:
#   python bench/mixed_vs_r.py --write-studies /tmp/mixed_studies [--big]
#   Rscript tests/analysis/data/mixed_studies_reference.R /tmp/mixed_studies tests/analysis/data lmm
#   Rscript tests/analysis/data/mixed_studies_reference.R /tmp/mixed_studies tests/analysis/data clmm 101:106
# "lmm": the LMMs of every study; "clmm": the CLMMs (seconds per fit in R) of the balanced
# studies of the given seeds (default 101:106).
# R 4.2.2, lme4 1.1.31, lmerTest 3.1.3, ordinal 2022.11.16, emmeans 1.8.4.1.
# Writes lmm_reference.csv and clmm_reference.csv (long: study, model, quantity, name, value).
suppressMessages({library(ordinal); library(lme4); library(lmerTest); library(emmeans)})
emm_options(lmerTest.limit = 1e6, pbkrtest.limit = 0)
args <- commandArgs(trailingOnly = TRUE)
src <- args[1]; out <- args[2]
what <- args[3]
clmm_seeds <- if (length(args) > 3) eval(parse(text = args[4])) else 101:106
studies <- sub("_ratings.csv$", "", list.files(src, "_ratings.csv$"))
flush_rows <- function() {     # append each study's rows as it finishes
  if (!length(rows)) return(invisible())
  res <- do.call(rbind, rows)
  res$value <- ifelse(is.na(res$value), NA, sprintf("%.15g", res$value))
  path <- file.path(out, paste0(what, "_reference.csv"))
  write.table(res, path, sep = ",", row.names = FALSE, qmethod = "double",
              col.names = !file.exists(path), append = file.exists(path))
  rows <<- list()
}
rows <- list()
add <- function(study, model, quantity, name, value)
  rows[[length(rows) + 1]] <<- data.frame(study = study, model = model, quantity = quantity,
                                          name = name, value = value)
# lme4's bobyqa with tight tolerances: its optimum to ~1e-10 in theta (the default rhoend 2e-7
# leaves ~1e-7 in theta, 1e-7 relative in the estimates)
lctrl <- lmerControl(optimizer = "bobyqa", optCtrl = list(rhobeg = 0.2, rhoend = 1e-11, maxfun = 1e5))
# clmm with ucminf and the inner (conditional-mode) loop to gradTol 1e-10; where ordinal's inner
# line search cannot reach that, gradTol 1e-6 (recorded as quantity "gradtol")
cctrl <- function(gt) clmm.control(method = "ucminf", grtol = 1e-10, xtol = 1e-14, maxeval = 10000,
                                   gradTol = gt, maxLineIter = 200, maxIter = 500)
fit_clmm <- function(study, model, formula, data, nagq) {
  for (gt in c(1e-10, 1e-6)) {
    m <- tryCatch(clmm(formula, data = data, link = "logit", nAGQ = nagq, control = cctrl(gt)),
                  error = function(e) e)
    if (!inherits(m, "error")) break
  }
  if (inherits(m, "error")) { add(study, model, "error", conditionMessage(m), NA); return(invisible()) }
  cs <- coef(summary(m))
  add(study, model, "estimate", rownames(cs), cs[, 1]); add(study, model, "se", rownames(cs), cs[, 2])
  add(study, model, "sd", "participant", sqrt(as.numeric(VarCorr(m)[[1]])))
  add(study, model, "loglik", "", as.numeric(logLik(m)))
  add(study, model, "maxgrad", "", max(abs(m$gradient)))
  add(study, model, "condH", "", summary(m)$condHess)
  add(study, model, "gradtol", "", gt)
}
for (s in studies) {
  d <- read.csv(file.path(src, paste0(s, "_ratings.csv")))
  d$v_cond <- factor(d$v_cond, levels = c("negative", "neutral", "positive"))
  d$a_cond <- factor(d$a_cond, levels = c("low", "medium", "high"))
  d$participant <- factor(d$participant); d$animation <- factor(d$animation)
  seed <- as.integer(sub("^s([0-9]+)_.*", "\\1", s))
  if (what == "clmm" && (!grepl("_balanced$", s) || !(seed %in% clmm_seeds))) next
  add(s, "data", "rows", "", nrow(d))
  add(s, "data", "sum", "", sum(d$valence + d$arousal + d$dominance))
  if (what == "lmm") for (dv in c("valence", "arousal", "dominance")) {
    d$rating <- d[[dv]]
    m <- lmerTest::lmer(rating ~ v_cond * a_cond + (1 | participant) + (1 | animation), data = d,
                        REML = TRUE, control = lctrl)
    cs <- coef(summary(m))                      # Satterthwaite df (lmerTest)
    for (q in c("Estimate", "Std. Error", "df", "Pr(>|t|)"))
      add(s, dv, q, rownames(cs), cs[, q])
    vc <- as.data.frame(VarCorr(m))
    add(s, dv, "variance", vc$grp, vc$vcov)
    add(s, dv, "remlcrit", "", REMLcrit(m))
    a <- anova(m, type = 3)                     # Satterthwaite F tests
    for (q in c("F value", "NumDF", "DenDF", "Pr(>F)")) add(s, dv, q, rownames(a), a[, q])
    for (f in c("v_cond", "a_cond")) {
      e <- summary(emmeans(m, as.formula(paste("pairwise ~", f)), lmer.df = "satterthwaite",
                           adjust = "none"))$contrasts
      for (q in c("estimate", "SE", "df", "p.value"))
        add(s, dv, paste0("emm_", q), as.character(e$contrast), e[[q]])
    }
  }
  if (what == "lmm") { flush_rows(); cat(s, "\n"); next }
  big <- nrow(d) > 10000
  if (!big) for (item in c("attention", "emotion")) {
    d$y <- factor(d[[item]], ordered = TRUE)
    fit_clmm(s, paste0(item, "_q1"), y ~ v_cond + a_cond + (1 | participant), d, 1)
  }
  g <- read.csv(file.path(src, paste0(s, "_medians.csv")))
  g$group <- factor(g$group, levels = c("designed_pre", "generated_pre", "designed_post", "generated_post"))
  for (scale in c("anthropomorphism", "animacy")) for (q in c(1, 10)) {
    x <- g[g$scale == scale, ]
    x$y <- factor(x$median, levels = sort(unique(x$median)), ordered = TRUE)
    fit_clmm(s, paste0(scale, "_q", q), y ~ group + (1 | participant), x, q)
  }
  flush_rows(); cat(s, "\n")
}
