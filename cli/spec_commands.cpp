// `fmp spec validate|prompt`: check scene specs against the schema, print the LLM authoring prompt.
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "fmp/core/error.h"
#include "fmp/core/robot_model.h"
#include "fmp/generator/spec_validator.h"

namespace fmp::cli {

void addSpecCommands(CLI::App& app, Action& action) {
  CLI::App* spec =
      app.add_subcommand("spec", "Validate scene specs; print the LLM prompt for writing one");
  spec->require_subcommand(1);

  auto files = std::make_shared<std::vector<std::string>>();
  CLI::App* validate = spec->add_subcommand(
      "validate", "Check spec files against the schema and the semantic rules; list every problem");
  validate->add_option("FILE", *files, "Spec JSON files")->required();
  validate->callback([&action, files] {
    action = [files] {
      bool all_ok = true;
      for (const std::string& file : *files) {
        const std::vector<generator::SpecProblem> problems = generator::validateSpecFile(file);
        if (problems.empty()) std::cout << file << ": ok\n";
        for (const generator::SpecProblem& p : problems)
          std::cout << generator::formatProblem(file, p) << "\n";
        all_ok = all_ok && problems.empty();
      }
      return all_ok ? 0 : 1;
    };
  });

  struct PromptOptions {
    std::string urdf = FMP_DEFAULT_URDF;
    std::string hint;
    std::vector<std::string> examples = generator::defaultPromptExamples();
    std::string template_path = generator::defaultPromptTemplatePath();
    int samples = 20000;
  };
  auto options = std::make_shared<PromptOptions>();
  CLI::App* prompt =
      spec->add_subcommand("prompt", "Print the prompt asking an LLM for one new family spec");
  prompt->add_option("--urdf", options->urdf, "Robot whose reach the prompt states")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  prompt->add_option("--hint", options->hint,
                     "What kind of workspace to ask for, e.g. \"a kitchen counter\"");
  prompt
      ->add_option("--examples", options->examples,
                   "Training specs shown as examples (comma-separated)")
      ->delimiter(',')
      ->check(CLI::ExistingFile);
  prompt->add_option("--template", options->template_path, "Prompt template")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  prompt->add_option("--samples", options->samples, "Random configurations for the reach estimate")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000000));
  prompt->callback([&action, options] {
    action = [options] {
      const RobotModel robot = RobotModel::fromUrdfFile(options->urdf);
      generator::PromptInputs inputs;
      inputs.robot_name = robot.name();
      inputs.reach = generator::estimateReach(robot, options->samples);
      inputs.hint = options->hint;
      inputs.examples = options->examples;
      std::ifstream in(options->template_path, std::ios::binary);
      if (!in) throw Error(options->template_path + ": cannot open the prompt template");
      const std::string text((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
      std::cout << generator::renderSpecPrompt(text, options->template_path, inputs);
      return 0;
    };
  });
}

}  // namespace fmp::cli
